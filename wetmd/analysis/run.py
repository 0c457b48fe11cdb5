"""Analysis of whole runs: every observable of the paper from an H5MD file of either engine.

`analyze_run` reads one run file and returns a summary dict (scalars and time series);
`write_report` draws the figures for one or several runs on shared axes and writes
``summary.json`` and ``summary.md``.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np

from ..io.h5md import RunFile
from .clusters import (
    BINS_PER_DECADE,
    FRACTAL_MIN_MASS,
    MIN_PER_BIN,
    Clusters,
    fractal_dimension_interval,
    fractal_fit,
)
from .cooling import (
    LATE_BELOW,
    MIN_FIT_SAMPLES,
    early_samples,
    fit_gamma,
    fit_t0,
    gamma_interval,
    late_samples,
)
from .growth import (
    SCALING_START,
    fit_growth,
    fit_growth_from,
    fit_growth_scaling,
    growth_octaves,
)
from .partition import cluster_energies
from .structure import (
    TWO_REGIME_MIN_MASS,
    box_counting,
    box_counting_fit,
    partial_clusters,
    partial_fit_points,
    two_regime_fit,
)

ON_SCHEDULE = 1e-4
"""Relative tolerance of a snapshot's time against its schedule: the MD's snapshot at t0
lands on the step nearest t0, up to half a step (about 1e-5 t0) before it."""

ASYMPTOTIC_TEMPERATURE = 0.06
"""The coordination number's asymptotic value is taken when T first drops below this [dE] (Fig. 19)."""


def _finite(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def analyze_run(path: str | Path, starts: int = 100, seed: int = 0) -> dict:
    """Summary of one run: cooling fits, clusters per snapshot, partition, structure.

    Raises `ValueError` for a file that is not a readable wetmd run.
    """
    with RunFile(path) as run:
        scene = run.scene
        if scene is None:
            raise ValueError(f"{str(path)!r} has no /parameters/wetmd scene: not a wetmd run file")
        box = run.box()
        time, temperature = run.observable("temperature")
        if len(time) < 2:
            raise ValueError(f"{str(path)!r}: fewer than 2 samples of the temperature (truncated run?)")
        snapshot_times = run.snapshot_times()
        metadata = run.metadata
        status = metadata.get("status", "complete")
        if status.startswith("failed"):  # the samples from the failure on are not to be trusted
            failed_at = float(metadata.get("failed_at", time[-1]))  # files before failed_at: the last sample
            time, temperature = time[time < failed_at], temperature[time < failed_at]
            snapshot_times = snapshot_times[snapshot_times < failed_at]
            if len(time) < 2:
                raise ValueError(f"{str(path)!r}: {status}; fewer than 2 samples before it to analyse")
        summary = _summarise(path, run, scene, box, time, temperature, snapshot_times, metadata, starts, seed)
        summary["status"] = status
        return summary


def status_note(run: dict) -> str | None:
    """One line naming a run that did not complete (failed, interrupted, still running),
    and what the analysis left out; None for a complete run."""
    status = run.get("status", "complete")
    if status == "complete":
        return None
    t0 = run.get("t0_theory")
    last = run["time"][-1]
    upto = f"t = {last:.4g} tau" + (f" ({last / t0:.3g} t0)" if t0 else "")
    if status.startswith("failed"):
        return f"this run FAILED ({status}); the analysis uses its samples before the failure, up to {upto}"
    return f"this run did not complete (status: {status}); the analysis covers it up to {upto}"


def _summarise(path, run, scene, box, time, temperature, snapshot_times, metadata, starts, seed) -> dict:
    """The body of `analyze_run`, reading one snapshot at a time from the open `run`."""
    de = scene.rupture_energy
    t_init = scene["system"]["temperature"]
    t0 = scene.t0
    rng = np.random.default_rng(seed)

    series = {k: [] for k in ("cluster_count", "cluster_mass_mean", "largest_cluster_fraction",
                              "T_tr", "T_rot", "T_int", "dof_fraction_tr", "dof_fraction_rot", "dof_fraction_int",
                              "T_tr_without_percolating", "T_rot_without_percolating",
                              "T_int_without_percolating", "coordination_mean", "percolating",
                              "reaches_across", "bound_pairs_left_out", "multi_particle_clusters")}
    pooled_m, pooled_rg, pooled_k, last = [], [], [], None  # per pooled snapshot k
    distributions, coordination_at = [], None
    state = None
    for k, t in enumerate(snapshot_times):
        state = run.snapshot(k)
        clusters = Clusters(box, de).compute(state)
        energies = cluster_energies(clusters)
        part = energies.partition()  # every cluster: the paper's (Fig. 5)
        former = energies.partition(~clusters.percolating)  # percolating clusters left out
        coordination = clusters.coordination()[clusters.labels == clusters.largest]
        series["cluster_count"].append(int(clusters.count))
        series["multi_particle_clusters"].append(int(np.count_nonzero(clusters.masses >= 2)))
        series["cluster_mass_mean"].append(clusters.mean_mass)
        series["largest_cluster_fraction"].append(clusters.largest_fraction)
        for kind in ("tr", "rot", "int"):
            series[f"T_{kind}"].append(_finite(getattr(part, f"T_{kind}")))
            series[f"dof_fraction_{kind}"].append(getattr(part, f"f_{kind}") / (3 * state.n_particles))
            series[f"T_{kind}_without_percolating"].append(_finite(getattr(former, f"T_{kind}")))
        series["coordination_mean"].append(float(coordination.mean()))
        series["percolating"].append(bool(clusters.percolating.any()))
        series["reaches_across"].append(bool(clusters.reaches_across.any()))
        series["bound_pairs_left_out"].append(clusters.bound_left_out)
        distributions.append(clusters.size_distribution.tolist())
        if not math.isfinite(t0) or t >= t0 * (1 - ON_SCHEDULE):  # the aggregation regime (cut at percolation below)
            keep = ~clusters.percolating
            pooled_m.append(clusters.masses[keep])
            pooled_rg.append(clusters.radius_of_gyration()[keep])
            pooled_k.append(k)
        if coordination_at is None and state.temperature() < ASYMPTOTIC_TEMPERATURE * de:
            coordination_at = (float(t), float(coordination.mean()), np.bincount(coordination).tolist())
        last = (clusters, coordination)
    percolation_time = next((float(t) for t, p in zip(snapshot_times, series["percolating"]) if p), None)
    across_time = next((float(t) for t, p in zip(snapshot_times, series["reaches_across"]) if p), None)
    if percolation_time is not None:  # D_f of the aggregates: t0 <= t < t_p (Fig. 9)
        before = [snapshot_times[k] < percolation_time for k in pooled_k]
        pooled_m, pooled_rg, pooled_k = ([x for x, b in zip(pooled, before) if b]
                                         for pooled in (pooled_m, pooled_rg, pooled_k))
    pooled_times = [float(snapshot_times[k]) for k in pooled_k]
    trend = _fractal_trend(pooled_m, pooled_rg, pooled_times, t0)
    pooled_group = [np.full(len(m), k) for m, k in zip(pooled_m, pooled_k)]
    fractal_snapshots = len(pooled_m)
    if not pooled_m and last is not None:  # no snapshot in the regime: use the last one
        clusters = last[0]
        keep = ~clusters.percolating
        pooled_m, pooled_rg = [clusters.masses[keep]], [clusters.radius_of_gyration()[keep]]
        pooled_group = [np.zeros(int(keep.sum()), dtype=int)]
    masses = np.concatenate(pooled_m) if pooled_m else np.zeros(0)
    radii = np.concatenate(pooled_rg) if pooled_rg else np.zeros(0)
    groups = np.concatenate(pooled_group) if pooled_group else np.zeros(0, dtype=int)
    fractal = fractal_fit(masses, radii)

    summary = {
        "file": str(path), "engine": metadata.get("engine"), "n_particles": scene.n_particles,
        "film": scene["capillary"]["film"], "rupture_distance": scene.rupture_distance,
        "volume_fraction": scene["system"]["volume_fraction"], "T0": t_init, "rupture_energy": de,
        "t0_theory": _finite(t0), "t0_fit": None, "gamma_late": None, "late_start_time": None,
        "percolation_time": percolation_time, "reach_across_time": across_time,
        "fractal_time_window": [min(pooled_times), max(pooled_times)] if pooled_times else None,
        "fractal_snapshots": fractal_snapshots,
        "fractal_dimension_rg_trend": trend,
        "fractal_dimension_rg": _finite(fractal.d_f),
        "fractal_dimension_rg_ci": [_finite(v) for v in fractal_dimension_interval(masses, radii, groups, seed=seed)],
        "fractal_fit_window": [_finite(v) for v in fractal.window], "fractal_fit_bins": fractal.bins,
        "rg_log_prefactor": _finite(fractal.log_prefactor),
        "time": time.tolist(), "temperature": temperature.tolist(),
        "snapshot_time": snapshot_times.tolist(), **series, "size_distributions": distributions,
        "rg_mass": {"mass": masses.tolist(), "radius": radii.tolist()},
    }
    if math.isfinite(t0):
        summary["t0_fit_samples"] = early_samples(time, 0.5 * t0)
        try:
            summary["t0_fit"] = fit_t0(time, temperature, t_init, 0.5 * t0)
        except ValueError:
            pass
    gamma, t_late = fit_gamma(time, temperature, de) if de > 0 else (float("nan"), float("nan"))
    summary["gamma_late"], summary["late_start_time"] = _finite(gamma), _finite(t_late)
    summary["late_samples"] = late_samples(temperature, de) if de > 0 else 0
    interval = gamma_interval(time, temperature, de) if de > 0 else (float("nan"), float("nan"))
    summary["gamma_late_ci"] = [_finite(v) for v in interval]
    onset = fit_growth_from(snapshot_times, series["cluster_count"], t0, t0, series["largest_cluster_fraction"])
    summary["growth_exponent_t0"] = _finite(onset.xi)  # the paper's method: t* = t0
    scaling = fit_growth_scaling(snapshot_times, series["cluster_count"], t0, percolation_time,
                                 series["largest_cluster_fraction"])  # the paper's reading: 2 t0 to t_p
    summary["growth_exponent_scaling"] = _finite(scaling.xi)
    summary["growth_exponent_scaling_ci"] = [_finite(v) for v in scaling.xi_interval]
    summary["growth_window_scaling"] = [_finite(v) for v in scaling.window]
    summary["growth_snapshots_scaling"] = scaling.points
    summary["growth_snapshots_t0"] = onset.points
    summary["growth_exponent_t0_ci"] = [_finite(v) for v in onset.xi_interval]
    summary["growth_window_t0"] = [_finite(v) for v in onset.window]
    summary["growth_octaves_t0"] = growth_octaves(snapshot_times, series["cluster_count"], t0, t0,
                                                  series["largest_cluster_fraction"])
    growth = fit_growth(snapshot_times, series["cluster_count"], t0, series["largest_cluster_fraction"])
    summary["growth_exponent"] = _finite(growth.xi)
    summary["growth_t_star"] = _finite(growth.t_star)
    summary["growth_exponent_ci"] = [_finite(v) for v in growth.xi_interval]
    summary["growth_window"] = [_finite(v) for v in growth.window]
    if last is not None:
        clusters, coordination = last
        summary["largest_cluster_time"] = float(snapshot_times[-1])
        # the paper's T -> T_int at late times (Fig. 5): the internal part of the last snapshot's T
        t_int, t_gas = series["T_int"][-1], state.temperature()
        summary["T_int_over_T_end"] = t_int / t_gas if t_int is not None and t_gas > 0 else None
        members = np.flatnonzero(clusters.labels == clusters.largest)
        summary["largest_cluster_mass"] = len(members)
        fits = len(members) >= TWO_REGIME_MIN_MASS
        sizes, counts = box_counting(state.positions[members], box.length)
        box_fit, window = box_counting_fit(sizes, counts, len(members), box.length) if fits else (None, (None, None))
        summary["box_counting"] = {"size": sizes.tolist(), "count": counts.tolist()}
        summary["box_counting_window"] = [_finite(v) for v in window]
        summary["fractal_dimension_box"] = _finite(-box_fit.slope_small) if box_fit else None
        summary["fractal_dimension_box_large"] = _finite(-box_fit.slope_large) if box_fit else None
        summary["box_crossover_length"] = _finite(box_fit.crossover) if box_fit else None
        summary["box_crossover_count"] = _finite(box_fit.at_crossover) if box_fit else None
        if len(members) >= 8:
            m, r = partial_clusters(clusters, clusters.largest, starts, rng)
            use = partial_fit_points(m, r)
            fit = two_regime_fit(m[use], r[use]) if use.sum() >= 2 and fits else None
            summary["partial_clusters"] = {"mass": m.tolist(), "radius": r.tolist()}
            summary["fractal_dimension_partial_small"] = _finite(1 / fit.slope_small) if fit else None
            summary["fractal_dimension_partial_large"] = _finite(1 / fit.slope_large) if fit else None
            summary["partial_crossover_mass"] = _finite(fit.crossover) if fit else None
            summary["partial_crossover_radius"] = _finite(fit.at_crossover) if fit else None
        final = coordination_at or (float(snapshot_times[-1]), float(coordination.mean()), np.bincount(coordination).tolist())
        summary["coordination_final"] = final[1]
        summary["coordination_final_time"] = final[0]
        summary["coordination_final_reached_threshold"] = coordination_at is not None
        summary["coordination_histogram"] = final[2]
    return summary


TREND_WINDOW = 0.5
"""[t0]: the width of the windows of `fractal_dimension_rg_trend`."""


def _fractal_trend(masses, radii, times, t0) -> list:
    """D_f from r_g(m) in successive windows of TREND_WINDOW t0 over the pooled snapshots
    (`masses[k]`, `radii[k]` at `times[k]`): [[t_from, t_to, D_f], ...] [time], the last
    window ending at the last snapshot, D_f None where a window has too few clusters to
    fit. A last window holding under half the snapshots of the one before it joins that
    one, so that no D_f rests on a lone end snapshot (the last snapshot on a window's edge
    made a window of its own)."""
    if not times or not math.isfinite(t0):
        return []
    width, windows = TREND_WINDOW * t0, []
    start = min(times)
    while start <= max(times):
        inside = [k for k, t in enumerate(times) if start <= t < start + width]
        if inside:
            windows.append([start, start + width, inside])
        start += width
    if len(windows) >= 2 and 2 * len(windows[-1][2]) < len(windows[-2][2]):
        last = windows.pop()
        windows[-1] = [windows[-1][0], last[1], windows[-1][2] + last[2]]
    out = []
    for start, end, inside in windows:
        fit = fractal_fit(np.concatenate([masses[k] for k in inside]), np.concatenate([radii[k] for k in inside]))
        out.append([float(start), float(min(end, max(times))), _finite(fit.d_f)])
    return out


SUMMARY_KEYS = ("t0_theory", "t0_fit", "gamma_late", "percolation_time", "fractal_dimension_rg",
                "growth_exponent_scaling", "growth_exponent_t0", "growth_exponent", "fractal_dimension_box",
                "coordination_final", "T_int_over_T_end")


def describe_value(run: dict, key: str) -> str:
    """A summary value for people: the number, or why there is none (e.g. no late regime)."""
    value = run.get(key)
    t_end = run["time"][-1] if run.get("time") else float("nan")
    t0 = run.get("t0_theory")
    ends = f"t = {t_end / t0:.3g} t0" if t0 else f"t = {t_end:.4g}"
    if key == "fractal_dimension_rg" and value is not None:
        low, high = run.get("fractal_dimension_rg_ci") or (None, None)
        interval = f" [{low:.3g}, {high:.3g}]" if low is not None and high is not None else ""
        pooled = run.get("fractal_snapshots", 0)
        if pooled == 0:
            where = "the last snapshot alone, before t0: no snapshot in the aggregation regime"
        else:
            where = f"{pooled} snapshot{'s' if pooled > 1 else ''} in t0 <= t < t_p"
        return f"{value:.3g}{interval} (from {where})"
    if key == "coordination_final" and value is not None and not run.get("coordination_final_reached_threshold"):
        return f"{value:.3g} (last snapshot: T stays above {ASYMPTOTIC_TEMPERATURE} dE)"
    if key == "gamma_late" and value is not None:
        low, high = run.get("gamma_late_ci") or (None, None)
        return f"{value:.4g}" + (f" [{low:.3g}, {high:.3g}]" if low is not None and high is not None else "")
    if key == "growth_exponent_scaling" and value is not None:
        low, high = run.get("growth_exponent_scaling_ci") or (None, None)
        interval = f" [{low:.3g}, {high:.3g}]" if low is not None and high is not None else ""
        start, end = run["growth_window_scaling"]
        return f"{value:.3g}{interval} (t* = t0, snapshots {start / t0:.3g}-{end / t0:.3g} t0: the scaling regime)"
    if key in ("growth_exponent_t0", "growth_exponent") and value is not None:
        low, high = run.get(f"{key}_ci") or (None, None)
        interval = f" [{low:.3g}, {high:.3g}]" if low is not None and high is not None else ""
        onset = "t* = t0" if key == "growth_exponent_t0" else f"t* = {run['growth_t_star'] / t0:.3g} t0 fitted" \
            if t0 and run.get("growth_t_star") is not None else "t* fitted"
        local = ""
        if key == "growth_exponent_t0" and t0 and run.get("growth_octaves_t0"):
            local = "; by octave of t - t0: " + ", ".join(f"{xi:.2g} ({(a - t0) / t0:.2g}-{(b - t0) / t0:.2g} t0)"
                                                          for a, b, xi in run["growth_octaves_t0"])
        return f"{value:.3g}{interval} ({onset}{local})"
    if value is not None:
        return f"{value:.4g}" if isinstance(value, float) else str(value)
    growth_reason = (f"not fitted: {run.get('growth_snapshots_t0', 0)} snapshots after t0 before the largest "
                     f"cluster holds half the particles, fewer than 5 (up to {ends})")
    reasons = {
        "growth_exponent_scaling": (f"not fitted: {run.get('growth_snapshots_scaling', 0)} snapshots from "
                                    f"{SCALING_START:g} t0 to the percolation time, fewer than 5 (up to {ends})"),
        "growth_exponent_t0": growth_reason,
        "growth_exponent": growth_reason,
        "t0_theory": "none (dry gas: no early law)",
        "t0_fit": (f"not fitted ({run.get('t0_fit_samples', 0)} points in 0 < t <= t0/2, fewer than "
                   f"{MIN_FIT_SAMPLES})" if run.get("t0_fit_samples", 0) < MIN_FIT_SAMPLES else
                   "not fitted (the temperature does not fall)"),
        "gamma_late": (f"not fitted: no late regime (T stays above {LATE_BELOW} dE up to {ends})"
                       if not run.get("late_samples") else
                       f"not fitted ({run['late_samples']} samples below {LATE_BELOW} dE, fewer than 3)"),
        "percolation_time": f"no percolating cluster up to {ends}",
        "fractal_dimension_rg": f"not fitted (fewer than 2 bins of {MIN_PER_BIN}+ clusters of mass >= "
                                f"{FRACTAL_MIN_MASS})",
        "fractal_dimension_box": (f"not fitted (largest cluster of {run.get('largest_cluster_mass')} particles; the "
                                  f"two-regime fit needs {TWO_REGIME_MIN_MASS}+)"
                                  if run.get("largest_cluster_mass", 0) < TWO_REGIME_MIN_MASS else
                                  "not fitted (too few box sizes between the saturations)"),
        "coordination_final": "none (no snapshot)",
        "T_int_over_T_end": "none: no internal degrees of freedom at the last snapshot (every particle single) or T = 0",
    }
    return reasons.get(key, "none")


def write_report(paths, out_dir: str | Path, starts: int = 100) -> dict:
    """Analyse each run file; write summary.json, summary.md and PNG figures to `out_dir`.

    The folder is made only once every run has been read, and removed again if the
    report fails after that (where this call made it): a failed analysis leaves nothing.
    """
    out = Path(out_dir)
    runs = [analyze_run(p, starts=starts) for p in paths]
    made = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        return _write_summary(runs, out)
    except BaseException:
        if made:
            shutil.rmtree(out, ignore_errors=True)
        raise


def _write_summary(runs: list[dict], out: Path) -> dict:
    summary = {"runs": runs}
    if len(runs) == 1:
        summary.update(runs[0])
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    from .figures import draw_all

    figures = draw_all(runs, out)
    lines = ["# wetmd analysis", ""]
    notes = [(Path(run["file"]).name, status_note(run)) for run in runs]
    lines += [f"**{name}: {note}.**" for name, note in notes if note]
    lines += [""] if any(note for _, note in notes) else []
    header = "| run | " + " | ".join(SUMMARY_KEYS) + " |"
    lines += [header, "|" + " --- |" * (len(SUMMARY_KEYS) + 1)]
    for run in runs:
        cells = [describe_value(run, k) for k in SUMMARY_KEYS]
        lines.append(f"| {Path(run['file']).name} ({run['engine']}, {run['film']} film, N = {run['n_particles']}) | "
                     + " | ".join(cells) + " |")
    lines += ["", f"fractal_dimension_rg: D_f from r_g(m) of the clusters of mass >= {FRACTAL_MIN_MASS} in "
              f"t0 <= t < t_p (before percolation; percolating ones left out), fitted on {BINS_PER_DECADE} bins per "
              "decade of m, "
              "with its 95 % bootstrap interval over snapshots and the clusters within them.",
              "T_int_over_T_end: the internal motion's temperature T_int (every cluster) over the gas temperature "
              "at the last snapshot; the paper's T -> T_int at late times (Fig. 5) reads 1.", ""]
    lines += figures.markdown()
    (out / "summary.md").write_text("\n".join(lines))
    return summary
