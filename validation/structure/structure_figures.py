"""The structure study's figure (structure.png): percolation, growth, collapse, partition
and the largest cluster's two regimes, one panel each."""

from __future__ import annotations

import math

import numpy as np
from structure_checks import COLLAPSE_WINDOW

from wetmd import study


def _key(e: dict) -> tuple:
    return e["boundaries"], e["n_particles"], e["volume_fraction"], e["film"]


def _label(e: dict) -> str:
    return f"{e['boundaries']} phi {e['volume_fraction']:.2%} {e['film']} N {e['n_particles']}"


def figure(entries, summaries):
    """Eight panels: the largest-cluster fraction (seed mean), the growth law n_cl against
    t - t0 (the paper's t* = t0) and its local exponent per octave of t - t0, the
    size-distribution collapse, T(t) beside the late law (Fig. 4), the energy partition over
    every cluster, and the largest cluster's partial clusters and box counts."""
    from wetmd.analysis.growth import COLLAPSE_BINS, ONSET_GAP, binned_distribution

    plt = study.pyplot()

    fig, ((perc, growth, octaves, collapse), (cooling, partition, partial, boxes)) = plt.subplots(2, 4,
                                                                                                figsize=(22, 9))
    for k, e in enumerate(entries):
        label = _label(e)
        perc.plot(e["largest_cluster_fraction"]["time_over_t0"], e["largest_cluster_fraction"]["fraction"],
                  color=f"C{k}", label=label)
        s = summaries[_key(e)][0]
        t = np.array(s["snapshot_time"]) / s["t0_theory"]
        later = t >= 1.0 + ONSET_GAP  # the snapshot at t0 lies 1e-6 t0 after it (growth.ONSET_GAP)
        growth.loglog(t[later] - 1.0, np.array(s["cluster_count"])[later], "o-", ms=2, color=f"C{k}",
                      label=f"{label}: xi {e['growth_exponent_t0']:.2f}")
    perc.set(xlabel="t / t0", ylabel="largest cluster / N", title="largest-cluster fraction (seed mean)")
    perc.legend(fontsize=7)
    growth.set(xlabel="(t - t0) / t0", ylabel="clusters n_cl", title="growth law, t* = t0 (first seed)")
    growth.legend(fontsize=7)
    octave_panel(entries, summaries, octaves)
    cooling_panel(entries, summaries, cooling)
    first = max(entries, key=lambda e: (e["volume_fraction"] == entries[0]["volume_fraction"], e["n_particles"]))
    s = summaries[_key(first)][0]
    t0, n = s["t0_theory"], s["n_particles"]
    edges = 10.0 ** np.linspace(0.0, math.log10(n + 1), COLLAPSE_BINS + 1)
    for k, t in enumerate(s["snapshot_time"]):
        if COLLAPSE_WINDOW[0] <= t / t0 <= COLLAPSE_WINDOW[1] and not s["percolating"][k]:
            bins = binned_distribution(s["size_distributions"][k], edges, n)
            m, density = np.array([b[1] for b in bins]), np.array([b[2] for b in bins])
            collapse.loglog(m / s["cluster_mass_mean"][k], density * m**2, "o-", ms=3, label=f"{t / t0:.1f} t0")
    collapse.set(xlabel="m / m_bar", ylabel="N_m m^2 / N (log bins of m)",
                 title=f"collapse, {_label(first)} (first seed)")
    collapse.legend(fontsize=6, ncol=2)
    t = np.array(s["snapshot_time"]) / t0
    for key in ("T_tr", "T_rot", "T_int"):
        partition.semilogy(t, [np.nan if v is None or v <= 0 else v for v in s[key]], "o-", ms=2, label=key)
    partition.set(xlabel="t / t0", ylabel="T [dE]", title="energy partition over every cluster (Fig. 5), same run")
    partition.legend(fontsize=7)
    largest_cluster_panels(entries, summaries, partial, boxes)
    fig.tight_layout()
    return fig


def largest_cluster_panels(entries, summaries, partial, boxes):
    """Figs. 13 and 15 of the first seed of each thin-film (phi, N): r_g of the partial clusters
    against their mass, and the box count against the box edge, each over the mass of the
    largest cluster, with guides of D = 2 and 3."""
    for k, e in enumerate(entries):
        s = summaries[_key(e)][0]
        if "partial_clusters" not in s or e["film"] != "thin":
            continue
        label = _label(e)
        m, r = np.array(s["partial_clusters"]["mass"]), np.array(s["partial_clusters"]["radius"])
        partial.loglog(m[1:], r[1:], "o-", ms=2, color=f"C{k}",
                       label=f"{label}: D {e['fractal_dimension_partial_small_per_seed'][0]:.2f} / "
                             f"{e['fractal_dimension_partial_large_per_seed'][0]:.2f}")
        sizes, counts = np.array(s["box_counting"]["size"]), np.array(s["box_counting"]["count"])
        boxes.loglog(sizes, counts / counts.max(), "o-", ms=2, color=f"C{k}",
                     label=f"{label}: D {e['fractal_dimension_box_per_seed'][0]:.2f} / "
                           f"{e['fractal_dimension_box_large_per_seed'][0]:.2f}")
    m = np.geomspace(10.0, 3e4, 2)
    partial.loglog(m, 0.5 * m**0.5, "k--", lw=0.8, label="D = 2")
    partial.loglog(m, 0.7 * m ** (1 / 3), "k:", lw=0.8, label="D = 3")
    partial.set(xlabel="partial cluster mass m", ylabel="r_g [d]", title="partial clusters of the largest (Fig. 13)")
    partial.legend(fontsize=6)
    sizes = np.geomspace(1.0, 100.0, 2)
    boxes.loglog(sizes, 0.5 * sizes**-2.0, "k--", lw=0.8, label="D = 2")
    boxes.loglog(sizes, 2.0 * sizes**-3.0, "k:", lw=0.8, label="D = 3")
    boxes.set(xlabel="box edge l [d]", ylabel="boxes holding a centre / cluster mass",
              title="box counting of the largest (Fig. 15)")
    boxes.legend(fontsize=6)


def octave_panel(entries, summaries, ax):
    """The local xi with t* = t0 (`growth_octaves_t0`) of every seed against the middle of its
    octave of t - t0: where the slope the paper reads (2) is reached, if at all."""
    from wetmd.plotting import plain_log_ticks

    for k, e in enumerate(entries):
        for seed, s in enumerate(summaries[_key(e)]):
            t0, octaves = s["t0_theory"], s.get("growth_octaves_t0") or []
            middle = [math.sqrt((a - t0) * (b - t0)) / t0 for a, b, _ in octaves]
            ax.semilogx(middle, [xi for _, _, xi in octaves], "o-", ms=3, lw=0.8, color=f"C{k}",
                        label=_label(e) if seed == 0 else None)
    ax.axhline(2.0, color="k", ls="--", lw=0.8, label="the paper's xi = 2")
    plain_log_ticks(ax.xaxis)
    ax.set(xlabel="(t - t0) / t0, octave middle", ylabel="local xi (slope per octave)",
           title="growth exponent per octave of t - t0, t* = t0 (every seed)")
    ax.legend(fontsize=6)


def cooling_panel(entries, summaries, ax):
    """T / dE against t / t0 of each entry's first seed, with the late law dT/dt = -gamma
    exp(-dE / T) (Fig. 4) from where T first drops below 0.3 dE, at the seeds' mean gamma."""
    from wetmd.analysis.cooling import late_law

    for k, e in enumerate(entries):
        s = summaries[_key(e)][0]
        t0, de = s["t0_theory"], s["rupture_energy"]
        t, temperature = np.array(s["time"]), np.array(s["temperature"])
        ax.semilogy(t / t0, temperature / de, "-", lw=0.8, color=f"C{k}", label=_label(e))
        start, gamma = s.get("late_start_time"), e["gamma_late"]
        if start is not None and math.isfinite(gamma):
            late = t[t >= start]
            ax.semilogy(late / t0, late_law(late, gamma, start, float(np.interp(start, t, temperature)), de) / de,
                        "--", lw=1.2, color=f"C{k}", label=f"late law, gamma {gamma:.3g} (seed mean)")
    ax.set(xlabel="t / t0", ylabel="T / dE", title="cooling and the late law (Fig. 4), first seed")
    ax.legend(fontsize=6)


def dc_figure(records: list[dict]):
    """Figs. 17 and 19 from the d_c scan (`structure_checks.dc_coordination`): the mean
    coordination in the largest cluster against t / t0 (seed mean over the scan and its
    continuation, the seeds' range shaded), and its value at the end (seed mean with its
    95 % interval, each seed a dot; open: at the scan's end) against d_c, per film."""
    plt = study.pyplot()
    fig, (history, against) = plt.subplots(1, 2, figsize=(12, 4.6))
    styles = {"thin": "-", "thick": "--"}
    values = sorted({r["rupture_distance"] for r in records})
    for r in records:
        k = values.index(r["rupture_distance"])
        grid = np.asarray(r["history"][0]["time_over_t0"])
        coordination = np.array([np.interp(grid, h["time_over_t0"], h["coordination_mean"], right=np.nan)
                                 for h in r["history"]])
        history.plot(grid, np.nanmean(coordination, axis=0), styles.get(r["film"], ":"), lw=1.0, color=f"C{k}",
                     label=f"{r['film']}, d_c = {r['rupture_distance']} ({len(r['seeds'])} seeds)")
        history.fill_between(grid, np.nanmin(coordination, axis=0), np.nanmax(coordination, axis=0),
                             color=f"C{k}", alpha=0.15, lw=0)
    history.axhline(6.0, color="k", ls=":", lw=0.8, label="6, the isostatic limit as d_c -> d")
    history.set(xlabel="t / t0", ylabel="mean coordination, largest cluster", ylim=(5.5, None),
                title="coordination against time (Fig. 17; colour: d_c, line: film)\nseed mean, the seeds' "
                      "range shaded; from 5.5 up")
    history.legend(fontsize=6.5, ncol=2)
    for j, film in enumerate(sorted({r["film"] for r in records}, key=list(styles).index)):
        mine = [r for r in records if r["film"] == film]
        shift = 0.001 * (j - 0.5)  # the films side by side at each d_c
        d_c = np.array([r["rupture_distance"] for r in mine]) + shift
        mean = np.array([r["coordination_asymptotic_mean_ci"][0] for r in mine])
        low, high = (np.array([r["coordination_asymptotic_mean_ci"][1][i] for r in mine]) for i in (0, 1))
        colour = f"C{3 + j}"  # not the left panel's colours of d_c
        against.errorbar(d_c, mean, yerr=[mean - low, high - mean], fmt="o" + styles[film], color=colour,
                         capsize=3, label=f"{film} film: seed mean, 95 % interval")
        for x, r in zip(d_c, mine):
            against.plot([x] * len(r["coordination_asymptotic"]), r["coordination_asymptotic"], ".", color="k",
                         ms=3)
            against.plot(x, r["coordination_at_t_end_mean_ci"][0], "o", mfc="none", color=colour, ms=7)
    against.plot([], [], ".", color="k", label="each seed")
    against.plot([], [], "o", mfc="none", color="grey", label="seed mean at the scan's end (6 t0)")
    against.axhline(6.0, color="k", ls=":", lw=0.8)
    against.set(xlabel="rupture distance d_c [d]", ylabel="asymptotic mean coordination, largest cluster",
                title="coordination against d_c (Fig. 19; colour: film)\nwhere T < 0.06 dE, else at the "
                      "continuation's end")
    against.legend(fontsize=7)
    fig.tight_layout()
    return fig
