"""Figures of `wetmd analyze`: several runs on shared axes (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plotting import FigureLog, pyplot
from .cooling import early_law, late_law


def _label(run) -> str:
    return f"{Path(run['file']).stem} ({run['engine']}, {run['film']})"


def _scaled_time(run, key="time"):
    t = np.asarray(run[key], dtype=float)
    return t / run["t0_theory"] if run["t0_theory"] else t


def draw_all(runs, out: Path) -> FigureLog:
    """Draw every figure into `out`; returns the log of what was drawn."""
    plt = pyplot()
    log = FigureLog(out)
    save = log.save

    xlabel = r"$t / t_0$" if all(r["t0_theory"] for r in runs) else "t"

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for run in runs:
        x = _scaled_time(run)
        ax.semilogy(x, np.asarray(run["temperature"]) / run["T0"], ".", ms=3, label=_label(run))
        if run["t0_theory"]:
            grid = np.linspace(0, min(1.0, x.max()), 200)
            ax.semilogy(grid, early_law(grid, 1.0, 1.0) + 1e-300, "k-", lw=0.8)
        if run["gamma_late"]:
            t = np.asarray(run["time"])
            start = run["late_start_time"]
            late_t = t[t >= start]
            t_i = float(np.interp(start, t, run["temperature"]))
            fit = late_law(late_t, run["gamma_late"], start, t_i, run["rupture_energy"])
            ax.semilogy(late_t / (run["t0_theory"] or 1.0), fit / run["T0"], "r--", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$T / T_0$")
    ax.set_ylim(max(1e-4, min(np.min(r["temperature"]) / r["T0"] for r in runs) / 2), 1.5)
    ax.legend(fontsize=7, title="black: early law, red: late-law fit", title_fontsize=7)
    save(fig, "cooling.png", "Cooling against the early law T0 (1 - t/t0)^2 and the late law")

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for run in runs:
        x = _scaled_time(run, "snapshot_time")
        for key, style in (("T_tr", "o-"), ("T_rot", "s--"), ("T_int", "^:")):
            values = np.asarray(run[key]) / run["T0"]
            ax.semilogy(x, np.where(values > 0, values, np.nan), style, ms=3, label=f"{key} {_label(run)}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$T_x / T_0$")
    ax.legend(fontsize=6)
    save(fig, "partition.png", "Energy partition: translation, rotation, internal")

    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4))
    for run in runs:
        for t, dist, m_bar in zip(_scaled_time(run, "snapshot_time"), run["size_distributions"],
                                  run["cluster_mass_mean"]):
            dist = np.asarray(dist, dtype=float)
            m = np.flatnonzero(dist)
            if len(m) == 0:
                continue
            left.loglog(m, dist[m], ".", ms=3, label=f"t = {t:.2g}")
            right.loglog(m / m_bar, m**2 * dist[m], ".", ms=3)
    left.set_xlabel("m")
    left.set_ylabel(r"$N_m$")
    left.legend(fontsize=6)
    right.set_xlabel(r"$m / \bar m$")
    right.set_ylabel(r"$m^2 N_m$")
    save(fig, "mass_distribution.png", "Cluster mass distribution and its scaling collapse")

    fig, ax = plt.subplots(figsize=(5, 4))
    for run in runs:
        x = _scaled_time(run, "snapshot_time")
        label = f"{_label(run)}: xi = {run['growth_exponent']:.3g}" if run.get("growth_exponent") else _label(run)
        ax.loglog(x[x > 0], np.asarray(run["cluster_mass_mean"])[x > 0], "o-", ms=3, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"mean cluster mass $\bar m$")
    ax.legend(fontsize=7)
    save(fig, "growth.png", "Cluster growth: mean mass against time (growth exponent xi over t0..2t0)")

    fig, ax = plt.subplots(figsize=(5, 4))
    for run in runs:
        m, r = np.asarray(run["rg_mass"]["mass"]), np.asarray(run["rg_mass"]["radius"])
        use = (m >= 2) & (r > 0)
        ax.loglog(m[use], r[use], ".", ms=2, alpha=0.5, label=f"{_label(run)}: D_f = {run['fractal_dimension_rg']}")
    ax.set_xlabel("cluster mass m")
    ax.set_ylabel(r"$r_g$ [d]")
    ax.legend(fontsize=7)
    save(fig, "rg_mass.png", "Radius of gyration against mass (fractal dimension)")

    if any("box_counting" in r for r in runs):
        fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4))
        for run in runs:
            if "box_counting" in run:
                left.loglog(run["box_counting"]["size"], run["box_counting"]["count"], "o-", ms=3, label=_label(run))
            if "partial_clusters" in run:
                right.loglog(run["partial_clusters"]["mass"], run["partial_clusters"]["radius"], "o-", ms=3)
        left.set_xlabel("box edge l [d]")
        left.set_ylabel(r"$N_{box}$")
        left.legend(fontsize=7)
        right.set_xlabel("partial cluster mass")
        right.set_ylabel(r"$r_g$ [d]")
        save(fig, "largest_cluster.png", "Largest cluster: box counting and partial clusters")

        fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4))
        for run in runs:
            hist = np.asarray(run.get("coordination_histogram", []), dtype=float)
            if hist.sum():
                left.bar(np.arange(len(hist)), hist / hist.sum(), alpha=0.5, label=_label(run))
            right.plot(_scaled_time(run, "snapshot_time"), run["coordination_mean"], "o-", ms=3)
        left.set_xlabel("coordination number")
        left.set_ylabel("fraction of particles")
        left.legend(fontsize=7)
        right.set_xlabel(xlabel)
        right.set_ylabel("mean coordination (largest cluster)")
        save(fig, "coordination.png", "Coordination numbers in the largest cluster")
    return log
