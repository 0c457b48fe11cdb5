"""Figures of `wetmd analyze`: several runs on shared axes (matplotlib, Agg backend).

Every figure names its runs in the legend, gives times as t/t0 (t0 of the early law,
from theory) and says which snapshot a single-snapshot panel shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plotting import FigureLog, empty_panel, plain_log_ticks, pyplot
from .cooling import early_law, late_law
from .growth import ONSET_GAP
from .summary import KINDS, RunSummary

FEW_CLUSTERS = 10
"""Below this many clusters of two or more particles, partition.png writes the count beside T_int."""


def _label(run: RunSummary) -> str:
    return f"{Path(run.file).stem} ({run.engine}, {run.film})"


def _when(run: RunSummary, time: float) -> str:
    return f"t = {time / run.t0_theory:.3g} t0" if run.t0_theory else f"t = {time:.4g}"


def draw_all(runs: list[RunSummary], out: Path) -> FigureLog:
    """Draw every figure of the runs' summaries into `out`; returns the log of what was drawn."""
    plt = pyplot()
    log = FigureLog(out)
    colours = {id(run): f"C{k % 10}" for k, run in enumerate(runs)}
    xlabel = r"$t / t_0$" if all(r.t0_theory for r in runs) else "t [tau]"
    _cooling(plt, log, runs, colours, xlabel)
    _partition(plt, log, runs, colours, xlabel)
    _mass_distribution(plt, log, runs)
    _growth(plt, log, runs, colours)
    _rg_mass(plt, log, runs, colours)
    if any(r.largest is not None for r in runs):
        _largest_cluster(plt, log, runs, colours)
        _coordination(plt, log, runs, colours, xlabel)
    return log


def _cooling(plt, log, runs, colours, xlabel):
    fig, ax = plt.subplots(figsize=(6, 4.2))
    early = late = False
    for run in runs:
        c = colours[id(run)]
        x = run.in_t0(run.time)
        ax.semilogy(x, run.temperature / run.T0, ".", ms=3, color=c, label=_label(run))
        if run.t0_theory:
            grid = np.linspace(0, min(1.0, x.max()), 200)
            ax.semilogy(grid, early_law(grid, 1.0, 1.0) + 1e-300, "-", color=c, lw=0.8)
            early = True
        gamma = run.cooling.gamma
        if gamma:
            t, start = run.time, run.cooling.late_start_time
            late_t = t[t >= start]
            t_i = float(np.interp(start, t, run.temperature))
            fit = late_law(late_t, gamma, start, t_i, run.rupture_energy)
            ax.semilogy(run.in_t0(late_t), fit / run.T0, "--", color=c, lw=1.0,
                        label=rf"late-law fit, $\gamma$ = {gamma:.3g}")
            late = True
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$T / T_0$")
    ax.set_ylim(max(1e-4, min(np.min(r.temperature) / r.T0 for r in runs) / 2), 1.5)
    title = []
    if early:
        title.append(r"solid: early law $T_0(1 - t/t_0)^2$, $t_0$ from theory")
    if late:
        title.append(r"dashed: late law $dT/dt = -\gamma e^{-\Delta E/T}$")
    ax.legend(fontsize=7, title="\n".join(title) or None, title_fontsize=7)
    caption = "Cooling: T/T0 against t/t0 (t0 of the early law, from theory), with the early law"
    caption += " and the late-law fit" if late else "; no late-law fit: no run reaches T < 0.3 dE"
    log.save(fig, "cooling.png", caption)


def _partition(plt, log, runs, colours, xlabel):
    from matplotlib.lines import Line2D

    fig, (top, ax) = plt.subplots(2, 1, figsize=(6.5, 7.0), sharex=True, gridspec_kw={"height_ratios": [1, 1.6]})
    floor = None
    for run in runs:
        for kind in KINDS:
            values = np.asarray(run.series.temperature(kind), dtype=float) / run.T0
            positive = values[values > 0]
            if len(positive):
                floor = positive.min() if floor is None else min(floor, positive.min())
    floor = (floor or 1e-4) / 3
    zeros = few = False
    styles = (("tr", "o", "-"), ("rot", "s", "--"), ("int", "^", ":"))
    for run in runs:
        c = colours[id(run)]
        x = run.in_t0(run.snapshot_time)
        for kind, marker, line in styles:
            top.plot(x, run.series.dof_fraction(kind), marker=marker, ls=line, ms=4, color=c)
            values = np.asarray(run.series.temperature(kind), dtype=float) / run.T0
            ax.semilogy(x, np.where(values > 0, values, np.nan), marker=marker, ls=line, ms=4, color=c)
            if (values <= 0).any():
                zeros = True
                ax.semilogy(x[values <= 0], np.full((values <= 0).sum(), floor), marker=marker, ls="none",
                            mfc="none", ms=6, color=c)
        t_int = np.asarray(run.series.T_int, dtype=float) / run.T0
        for k, count in enumerate(run.series.multi_particle_clusters):
            if 0 < count < FEW_CLUSTERS and t_int[k] > 0:  # a T_rot, T_int that rests on a handful of clusters
                few = True
                ax.annotate(str(count), (x[k], t_int[k]), textcoords="offset points", xytext=(0, -11), ha="center",
                            fontsize=6.5, color=c)
    names = {"tr": "translation", "rot": "rotation", "int": "internal motion"}
    kinds = [Line2D([], [], color="k", marker=marker, ls=line, ms=4, label=f"{names[kind]}: T_{kind}, f_{kind}")
             for kind, marker, line in styles]
    top.set_ylabel("fraction of the 3N\ndegrees of freedom")
    top.set_ylim(0, 1)
    top.legend(handles=[Line2D([], [], color=colours[id(run)], label=_label(run)) for run in runs], fontsize=7)
    top.set_title("Energy partition over every cluster, percolating ones included", fontsize=9)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$T_x / T_0$")
    if zeros:
        kinds.append(Line2D([], [], color="k", marker="o", mfc="none", ls="none", label="zero (lower edge)"))
    ax.legend(handles=kinds, fontsize=8)
    caption = ("Energy partition per snapshot over every cluster (percolating ones translate but do not "
               "rotate): the fractions of the 3N degrees of freedom (top) and the temperatures of "
               "translation T_tr, rotation T_rot, internal motion T_int (bottom; none where a kind has no "
               "degrees of freedom)")
    if zeros:
        caption += "; open markers on the lower edge: zero"
    if few:
        caption += (f"; a number under a T_int point: the clusters of two or more particles it rests on, where "
                    f"fewer than {FEW_CLUSTERS}")
    log.save(fig, "partition.png", caption)


def _mass_distribution(plt, log, runs):
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    markers = "osv^D<>p*h"
    cmap = pyplot().get_cmap("viridis")
    span = max(max(run.in_t0(run.snapshot_time).max() for run in runs), 1e-12)  # one time scale for all runs
    norm = Normalize(0.0, span)
    for k, run in enumerate(runs):
        times = run.in_t0(run.snapshot_time)
        marker = markers[k % len(markers)]
        for t, dist, m_bar in zip(times, run.series.size_distributions, run.series.cluster_mass_mean):
            dist = np.asarray(dist, dtype=float)
            m = np.flatnonzero(dist)
            if len(m) == 0:
                continue
            style = dict(marker=marker, ls="none", ms=3, color=cmap(norm(t)))
            left.loglog(m, dist[m], **style)
            right.loglog(m / m_bar, m**2 * dist[m], **style)
        left.plot([], [], marker=marker, ls="none", color="grey", label=_label(run))
    left.set_xlabel("cluster mass m")
    left.set_ylabel(r"$N_m$ (clusters of mass m)")
    left.legend(fontsize=7)
    right.set_xlabel(r"$m / \bar m$")
    right.set_ylabel(r"$m^2 N_m$")
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=right, pad=0.02)
    bar.set_label("t / t0" if runs[0].t0_theory else "t")
    caption = "Cluster mass distribution per snapshot (left) and its scaling collapse (right); colour: time"
    caption += ", marker: run" if len(runs) > 1 else ""
    log.save(fig, "mass_distribution.png", caption)


def _power_law(t, count, xi, onset):
    """A (t - onset)^-xi through the points (t, count), its prefactor their geometric mean."""
    scale = np.exp(np.mean(np.log(count) + xi * np.log(t - onset)))
    return scale * (t - onset) ** -xi


def _growth(plt, log, runs, colours):
    """n_cl against t - t0 (the paper's onset t* = t0): the fit with t* = t0 drawn solid over
    its window, the fit with t* free dashed over its own."""
    def after_onset(run):
        t0 = run.t0_theory or 0.0
        t = run.snapshot_time
        return (t > t0) & (t >= t0 * (1 + ONSET_GAP))  # the snapshot at t0 lies 1e-6 t0 after it

    if not any(after_onset(run).any() for run in runs):
        log.skip("growth.png", "no snapshot after t0 in any run (cluster growth n_cl ~ (t - t0)^-xi is read after "
                 "t0; run past t0, e.g. --set run.t_end=3)")
        return
    fig, ax = plt.subplots(figsize=(5.8, 4.2))
    scaled = bool(runs[0].t0_theory)
    drawn = False
    for run in runs:
        c = colours[id(run)]
        t0 = run.t0_theory or 0.0
        unit = run.t0_theory or 1.0
        t = run.snapshot_time
        count = np.asarray(run.series.cluster_count, dtype=float)
        after = after_onset(run)
        label = _label(run)
        onset, free = run.growth.onset, run.growth.free
        if onset.fitted:
            low, high = onset.xi_interval
            label += f": xi = {onset.xi:.3g} [{low:.3g}, {high:.3g}] with t* = t0"
            inside = (t >= onset.window[0]) & (t <= onset.window[1])
            ax.loglog((t[inside] - t0) / unit, _power_law(t[inside], count[inside], onset.xi, t0), "-", lw=1.0,
                      color=c)
            drawn = True
        if free.fitted:
            label += f"\n{free.xi:.3g} with t* = {free.t_star / unit:.3g}" + (" t0" if scaled else "") + \
                " fitted (dashed)"
            inside = (t >= free.window[0]) & (t <= free.window[1]) & after
            if inside.any():
                ax.loglog((t[inside] - t0) / unit, _power_law(t[inside], count[inside], free.xi, free.t_star), "--",
                          lw=0.8, color=c)
        if not onset.fitted and not free.fitted:
            label += f": not fitted ({int(after.sum())} snapshots after t0; the fit needs 5 before the largest " \
                     "cluster holds N/2)"
        ax.loglog((t[after] - t0) / unit, count[after], "o", ms=3, color=c, label=label)
    plain_log_ticks(ax.xaxis)
    ax.set_xlabel("(t - t0) / t0" if scaled else "t")
    ax.set_ylabel(r"clusters $n_{cl}$ (singles included)")
    ax.legend(fontsize=6.5)
    log.save(fig, "growth.png", "Cluster growth after t0: n_cl against t - t0, with n_cl ~ (t - t*)^-xi fitted "
             "while the largest cluster holds under half of the particles: t* = t0 as in the paper (solid) and "
             "t* fitted (dashed)" + ("" if drawn else "; no fit: too few snapshots after t0"))


def _rg_mass(plt, log, runs, colours):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for run in runs:
        c = colours[id(run)]
        fractal = run.fractal
        m, r = fractal.masses, fractal.radii
        use = (m >= 2) & (r > 0)
        ax.loglog(m[use], r[use], ".", ms=2, alpha=0.4, color=c)
        fit = fractal.fit
        if not fit.fitted:
            ax.plot([], [], ".", color=c, label=f"{_label(run)}: D_f not fitted")
            continue
        low, high = fractal.interval
        interval = f" [{low:.2f}, {high:.2f}]" if np.isfinite(low) and np.isfinite(high) else ""
        grid = np.geomspace(*fit.window, 50)
        ax.loglog(grid, np.exp(fit.log_prefactor) * grid ** (1 / fit.d_f), "-", color=c, lw=1.2,
                  label=f"{_label(run)}: D_f = {fit.d_f:.2f}{interval}")
    plain_log_ticks(ax.xaxis)
    plain_log_ticks(ax.yaxis)
    ax.set_xlabel("cluster mass m")
    ax.set_ylabel(r"radius of gyration $r_g$ [d]")
    ax.legend(fontsize=7)
    log.save(fig, "rg_mass.png", "Radius of gyration against mass, t0 <= t < t_p (before percolation): the line "
             "is the fit r_g ~ m^(1/D_f) on bins of log m over its window, D_f with its 95 % bootstrap interval "
             "(snapshots, then clusters)")


def _largest_cluster(plt, log, runs, colours):
    from .structure import TWO_REGIME_MIN_MASS, partial_fit_points

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
    for run in runs:
        largest, c = run.largest, colours[id(run)]
        if largest is None:
            continue
        label = f"{_label(run)}, {_when(run, run.largest_cluster_time)}"
        left.loglog(largest.box_sizes, largest.box_counts, "o", ms=3, color=c, label=label)
        if _finite_fit(largest.box_fit):
            _two_regimes(left, largest.box_fit, largest.box_window, c, "l")
        if largest.partial_mass is not None:
            mass, radius = largest.partial_mass, largest.partial_radius
            shown = partial_fit_points(mass, radius)
            right.loglog(mass[shown], radius[shown], "o", ms=3, color=c, label=label)
            if _finite_fit(largest.partial_fit):
                _two_regimes(right, largest.partial_fit, (mass[shown].min(), mass[shown].max()), c, "m")
    for axis in (left.xaxis, left.yaxis, right.xaxis, right.yaxis):
        plain_log_ticks(axis)
    left.set_xlabel("box edge l [d]")
    left.set_ylabel(r"occupied boxes $N_{box}$")
    left.set_title(r"box counting: $N_{box} \sim l^{-D}$", fontsize=9)
    left.legend(fontsize=7)
    right.set_xlabel("partial cluster mass m")
    right.set_ylabel(r"$r_g$ [d]")
    right.set_title(r"partial clusters: $m \sim r_g^{D}$", fontsize=9)
    if right.lines:
        right.legend(fontsize=7)
    else:
        empty_panel(right, "no partial clusters: the largest cluster has fewer than 8 particles")
    small = [run for run in runs if run.largest is None or run.largest.mass < TWO_REGIME_MIN_MASS]
    caption = ("Largest cluster at each run's last snapshot (time in the legend): box counting (left) and partial "
               "clusters grown from random members (right), with the two-regime fit (dashed; D of each regime in "
               "the legend) and its crossover (dotted)")
    if small:
        caption += (f"; no two-regime fit for a largest cluster under {TWO_REGIME_MIN_MASS} particles ("
                    + ", ".join(f"{Path(r.file).stem}: {r.largest.mass if r.largest else 0}" for r in small) + ")")
    log.save(fig, "largest_cluster.png", caption)


def _finite_fit(fit) -> bool:
    """Whether a two-regime fit was made and every number of it is finite."""
    return fit is not None and all(np.isfinite(v) for v in (fit.slope_small, fit.slope_large, fit.crossover,
                                                                fit.at_crossover))


def _two_regimes(ax, fit, window, colour, variable: str) -> None:
    """Draw a two-regime fit over `window` (x from, to), dashed, its D per regime (the
    slope's magnitude for box counting, `variable` "l"; its inverse for partial clusters,
    "m") and its crossover in the legend, the crossover a dotted vertical line: no label
    sits on the data or the ticks."""
    low, high = window
    dimensions = []
    for a, b, slope in ((low, min(fit.crossover, high), fit.slope_small), (max(fit.crossover, low), high, fit.slope_large)):
        if b <= a:
            continue
        x = np.geomspace(a, b, 20)
        ax.loglog(x, fit(x), "--", color=colour, lw=1.2)
        dimensions.append(-slope if variable == "l" else 1 / slope)
    if low < fit.crossover < high and fit.slope_small != fit.slope_large:  # one line: no crossover to mark
        ax.axvline(fit.crossover, color=colour, ls=":", lw=1)
        label = f"D = {dimensions[0]:.2f} below, {dimensions[1]:.2f} above {variable}_c = {fit.crossover:.3g}"
    else:
        label = f"D = {dimensions[0]:.2f} (one regime)"
    ax.plot([], [], "--", color=colour, label=label)


def _coordination(plt, log, runs, colours, xlabel):
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
    for run in runs:
        c = colours[id(run)]
        coordination = run.coordination
        hist = np.asarray(coordination.histogram if coordination else [], dtype=float)
        if hist.sum():
            left.bar(np.arange(len(hist)), hist / hist.sum(), alpha=0.5, color=c,
                     label=f"{_label(run)}, {_when(run, coordination.time)}")
        right.plot(run.in_t0(run.snapshot_time), run.series.coordination_mean, "o-", ms=3, color=c,
                   label=_label(run))
    left.set_xlabel("coordination number")
    left.set_ylabel("fraction of particles")
    left.legend(fontsize=7)
    right.set_xlabel(xlabel)
    right.set_ylabel("mean coordination (largest cluster)")
    right.legend(fontsize=7)
    log.save(fig, "coordination.png", "Coordination in the largest cluster: histogram when T first drops "
             "below 0.06 dE, else at the last snapshot (time in the legend), and its mean against time")
