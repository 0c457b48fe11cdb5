"""The structure study's checks against the paper and its report's tables.

Per (box, N, phi, film) the seeds' summaries (`wetmd.analysis.analyze_run`) give one
entry: each quantity's seed mean and 95 % interval (`wetmd.study.seed_interval`) and a
verdict per check (`CHECKS`: the paper's value, the tolerance, what the paper says).
"""

from __future__ import annotations

import math

import numpy as np
from structure_runs import LATE_END, T_END, nan, reference_paths, scene_of

from wetmd import study

CHECKS = {
    # key: (paper value, tolerance, what the paper says)
    "percolation_time_over_t0": {0.0195: (4.0, 1.0, "Sec. IV with Fig. 10 (N = 1 048 576): t_c, when a spanning "
                                                    "cluster is first observed, about 4 t0"),
                                 0.039: (2.5, 1.0, "Fig. 8 (N = 262 144): the largest cluster leaves the "
                                                   "distribution at about 2.5 t0 (an earlier event than spanning)")},
    "fractal_dimension_rg": (2.0, 0.3, "Fig. 9: D_f about 2 for t0 < t < t_p"),
    "growth_exponent_t0": (2.0, 0.5, "Fig. 12 and Eqs. 26-27: n_cl ~ (t - t*)^-xi with t* = t0, xi about 2"),
    "collapse_scatter_ratio": (0.0, 0.5, "Fig. 11: N_m m^2 collapses on m / m_bar; scatter of the collapsed "
                                         "curves over that of N_m(m), at most 0.5"),
    "fractal_dimension_partial_small": (2.0, 0.4, "Fig. 13: partial clusters of the largest, D_f about 2 at small m"),
    "fractal_dimension_partial_large": (3.0, 0.4, "Fig. 13: about 3 at large m"),
    "fractal_dimension_box": (2.0, 0.4, "Figs. 15-16: box counting, about 2 below the crossover length"),
    "fractal_dimension_box_large": (3.0, 0.4, "Figs. 15-16: about 3 above it"),
    "T_int_over_T_end": (1.0, 0.1, "Fig. 5: T -> T_int at late times (the motion left is internal to the clusters); "
                                   "T_int over T at the run's last snapshot"),
}
DC_CHECK = (6.0, 1.0, "Fig. 19: the thin film's asymptotic coordination falls towards 6 as d_c -> d")
"""The thin film's mean coordination in the largest cluster at the smallest d_c: within
the tolerance of 6, and below its value at the largest d_c."""
AGGREGATION_PHIS = (0.0195, 0.039)
"""The volume fractions of the paper's aggregation results (Figs. 8-12), where the
percolation time, D_f, xi and the collapse are checked; elsewhere they are reported."""
AGGREGATION_CHECKS = ("percolation_time_over_t0", "fractal_dimension_rg", "growth_exponent_t0",
                      "collapse_scatter_ratio")
PARTIAL_REACH = 10.0
"""The partial clusters' D_f at large m is checked where the box is at least this many
box-counting crossover lengths L_c wide, and reported as out of reach elsewhere. At
15.6 %, N = 32768 (L = 13 L_c), the local slope of log m against log r_g is 3 (>= 2.95)
from r_g of 3.0-4.0 L_c to 0.40-0.42 L (three seeds), where a partial cluster (a ball
about its seed) starts to meet its own periodic images and its mass saturates: a box
under about 8.5 L_c leaves no D = 3 regime, one of 10 L_c a factor 1.2 in r_g."""
REPORTED = ("growth_exponent", "growth_t_star_over_t0", "growth_exponent_t0_last_octave",
            "growth_last_octave_from_over_t0", "reach_across_time_over_t0",
            "fractal_dimension_rg_trend_range", "gamma_late", "box_crossover_length", "T_rot_over_T_tr",
            "T_int_over_T_tr", "T_rot_over_T_tr_without_percolating", "largest_cluster_fraction_end",
            "coordination_final")
"""Reported beside the checks, no tolerance: xi with t* fitted (the former method), t*,
the local xi with t* = t0 in the last octave of t - t0 before the largest cluster holds
half the particles and where that octave begins (`wetmd.analysis.growth.growth_octaves`),
the late law's gamma, the partition's ratios at the last snapshot where the largest
cluster holds under half the particles (every cluster; and percolating ones left out)."""
OWN_INTERVALS = {"fractal_dimension_rg": "fractal_dimension_rg_ci", "growth_exponent_t0": "growth_exponent_t0_ci",
                 "growth_exponent": "growth_exponent_ci", "gamma_late": "gamma_late_ci"}
"""The quantities with a run's own interval, used where there is one seed."""
COLLAPSE_WINDOW = (1.0, 2.0)
"""[t0]: the paper's scaling regime of N_m(t) (Fig. 11)."""


def collapse_scatter_ratio(summary: dict, t0: float) -> float:
    """`wetmd.analysis.growth.collapse_quality` of the snapshots in COLLAPSE_WINDOW before
    percolation."""
    from wetmd.analysis.growth import collapse_quality

    times = np.array(summary["snapshot_time"]) / t0
    use = [k for k, t in enumerate(times) if COLLAPSE_WINDOW[0] <= t <= COLLAPSE_WINDOW[1]
           and not summary["percolating"][k]]
    return collapse_quality([summary["size_distributions"][k] for k in use],
                            [summary["cluster_mass_mean"][k] for k in use], summary["n_particles"])


def derived(summary: dict) -> dict:
    """The study's quantities of one run summary, times in t0."""
    from wetmd.analysis.growth import LARGEST_FRACTION_LIMIT

    t0 = summary["t0_theory"]
    # the last snapshot where the largest cluster holds under half the particles (the growth
    # fit's limit), where the partition is read
    spread = [k for k, f in enumerate(summary["largest_cluster_fraction"]) if f < LARGEST_FRACTION_LIMIT]
    before = spread[-1] if spread else 0
    octaves = summary.get("growth_octaves_t0") or []
    out = {key: nan(summary.get(key)) for key in (
        "fractal_dimension_rg", "growth_exponent_t0", "growth_exponent", "fractal_dimension_partial_small",
        "fractal_dimension_partial_large", "fractal_dimension_box", "fractal_dimension_box_large",
        "box_crossover_length", "gamma_late", "coordination_final", "T_int_over_T_end")}
    out.update({f"{key}_own_interval": [nan(v) for v in summary.get(own) or (None, None)]
                for key, own in OWN_INTERVALS.items()})
    out.update({
        "percolation_time_over_t0": nan(summary["percolation_time"]) / t0,
        # the weaker criterion: a cluster whose spheres cover the box's width, loop or not
        "reach_across_time_over_t0": nan(summary["reach_across_time"]) / t0,
        "growth_t_star_over_t0": nan(summary.get("growth_t_star")) / t0,
        "growth_exponent_t0_last_octave": octaves[-1][2] if octaves else math.nan,
        "growth_last_octave_from_over_t0": (octaves[-1][0] - t0) / t0 if octaves else math.nan,
        "collapse_scatter_ratio": collapse_scatter_ratio(summary, t0),
        "fractal_dimension_rg_trend_range": _trend_range(summary.get("fractal_dimension_rg_trend", [])),
        "percolated": summary["percolation_time"] is not None,
        "continued": summary.get("continued_to_over_t0") is not None,
        "T_rot_over_T_tr": _ratio(summary["T_rot"][before], summary["T_tr"][before]),
        "T_int_over_T_tr": _ratio(summary["T_int"][before], summary["T_tr"][before]),
        "T_rot_over_T_tr_without_percolating": _ratio(summary["T_rot_without_percolating"][before],
                                                      summary["T_tr_without_percolating"][before]),
        "largest_cluster_fraction_end": summary.get("largest_cluster_fraction_continued",
                                                    summary["largest_cluster_fraction"][-1]),
    })
    return out


def _trend_range(trend) -> float:
    """max - min of the windowed D_f (`fractal_dimension_rg_trend`): 0 for no trend in time."""
    values = [w[2] for w in trend if w[2] is not None]
    return max(values) - min(values) if len(values) >= 2 else math.nan


def _ratio(a, b) -> float:
    """a / b, NaN where either is missing or b is 0."""
    a, b = nan(a), nan(b)
    return a / b if math.isfinite(b) and b != 0 else math.nan


def entry(key: tuple, runs: list[dict]) -> dict:
    """The report entry of one (box, N, phi, film) from its seeds' summaries."""
    boundaries, n, phi, film = key
    quantities = [derived(s) for s in runs]
    out = {"boundaries": boundaries, "n_particles": n, "volume_fraction": phi, "film": film, "seeds": len(runs),
           "t_end_over_t0": T_END[phi], "wall_s_per_run": float(np.mean([s["wall_s"] for s in runs])),
           "largest_cluster_fraction": {
               "time_over_t0": (np.array(runs[0]["snapshot_time"]) / runs[0]["t0_theory"]).tolist(),
               "fraction": np.mean([s["largest_cluster_fraction"] for s in runs], axis=0).tolist()}}
    for name in list(CHECKS) + list(REPORTED):
        own = quantities[0][f"{name}_own_interval"] if name in OWN_INTERVALS and len(quantities) == 1 else None
        out[name], out[f"{name}_interval"] = study.seed_interval([q[name] for q in quantities], own)
        out[f"{name}_per_seed"] = [q[name] for q in quantities]
    out["fractal_dimension_rg_ci"] = out["fractal_dimension_rg_interval"]
    out["growth_exponent_t0_ci"] = out["growth_exponent_t0_interval"]
    # the local xi with t* = t0 per octave of t - t0, per seed: [[from, to (t - t0) / t0, xi], ...]
    out["growth_octaves_t0_per_seed"] = [[[(a - s["t0_theory"]) / s["t0_theory"],
                                           (b - s["t0_theory"]) / s["t0_theory"], xi]
                                          for a, b, xi in s.get("growth_octaves_t0") or []] for s in runs]
    out["seeds_percolated"] = int(sum(q["percolated"] for q in quantities))
    out["seeds_continued"] = int(sum(q["continued"] for q in quantities))
    out["continuation_wall_s"] = [s["continuation_wall_s"] for s in runs if "continuation_wall_s" in s]
    out["continued_to_over_t0"] = LATE_END.get(phi)
    out["verdicts"] = verdicts(out)
    return out


def check_of(name: str, phi: float):
    """(paper value, tolerance, what the paper says) of check `name` at `phi`, or None
    where the paper gives no value to check at that phi."""
    if name in AGGREGATION_CHECKS and phi not in AGGREGATION_PHIS:
        return None
    spec = CHECKS[name]
    return spec[phi] if isinstance(spec, dict) else spec


def within(name: str, ours: float, spec) -> bool:
    """Whether `ours` meets check `name` of `spec` (`check_of`): |ours - paper| <= tolerance
    (the collapse ratio: ours <= tolerance); a value not measured (NaN) does not."""
    paper, tolerance, _ = spec
    return math.isfinite(ours) and (ours <= tolerance if name == "collapse_scatter_ratio"
                                    else abs(ours - paper) <= tolerance)


def verdicts(out: dict) -> dict:
    """Per checked quantity: "pass" when `within`, else "FAIL" (a quantity the runs could
    not measure fails, and so does the percolation time unless every seed percolated);
    "reported" where the paper gives no value at this phi; the partial clusters' large-m
    D_f is "out of reach" where the box is under PARTIAL_REACH crossover lengths wide."""
    result = {}
    for name in CHECKS:
        spec = check_of(name, out["volume_fraction"])
        result[name] = "reported" if spec is None else "pass" if within(name, out[name], spec) else "FAIL"
    if result["percolation_time_over_t0"] == "pass" and out["seeds_percolated"] < out["seeds"]:
        result["percolation_time_over_t0"] = "FAIL"
    length = scene_of(out["n_particles"], out["volume_fraction"], out["film"], 1).box_length
    widths = length / out["box_crossover_length"]
    if not widths >= PARTIAL_REACH:  # NaN (no crossover) included
        result["fractal_dimension_partial_large"] = f"out of reach (L = {widths:.1f} L_c)"
    return result


def report_row(e: dict, commit: str) -> dict:
    """The row of report.json's table of one entry: the keys a reader compares across
    boxes and sizes, beside the entry's whole record."""
    return {"boundaries": e["boundaries"], "n_particles": e["n_particles"], "volume_fraction": e["volume_fraction"],
            "film": e["film"], "percolation_time_over_t0": e["percolation_time_over_t0"],
            "fractal_dimension_rg": e["fractal_dimension_rg"], "growth_exponent": e["growth_exponent"],
            "growth_exponent_t0": e["growth_exponent_t0"], "growth_exponent_t0_ci": e["growth_exponent_t0_ci"],
            "T_rot_over_T_tr": e["T_rot_over_T_tr"], "commit": commit}


def markdown(entries: list[dict], made: dict, wall: float) -> list[str]:
    """The report's per-entry tables: each check (paper, tolerance, ours, verdict), then the
    reported quantities."""
    lines = ["# Structure formation past t0", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}; {wall / 60:.0f} min wall here. "
             "MD, the square-well law with the adaptive core (the defaults); the paper's box (walls in z, periodic in x and y) "
             "first, the periodic box beside it. Ours: seed mean [95 % interval].", ""]
    for e in entries:
        lines += [f"## {e['boundaries']}, phi = {e['volume_fraction']:.2%}, {e['film']} film, N = {e['n_particles']}, "
                  f"{e['seeds']} seed(s), to {e['t_end_over_t0']} t0 ({e['wall_s_per_run']:.0f} s per run)", "",
                  f"Percolated in {e['seeds_percolated']} of {e['seeds']} seed(s)"
                  + (f"; {e['seeds_continued']} seed(s) continued from {e['t_end_over_t0']} to "
                     f"{e['continued_to_over_t0']} t0 (no wrap-around by {e['t_end_over_t0']} t0; their largest "
                     "cluster analysed at the continuation's end)." if e["seeds_continued"]
                     else f" by {e['t_end_over_t0']} t0."), "",
                  "| quantity | paper | tolerance | ours | verdict |", "| --- | --- | --- | --- | --- |"]
        for name in CHECKS:
            paper, tolerance, what = check_of(name, e["volume_fraction"]) or (None, "-", "no value at this phi")
            low, high = e[f"{name}_interval"]
            lines.append(f"| {name} | {what} | {tolerance} | {e[name]:.3g} [{low:.3g}, {high:.3g}] | "
                         f"{e['verdicts'][name]} |")
        for name in REPORTED:
            low, high = e[f"{name}_interval"]
            lines.append(f"| {name} | reported | - | {e[name]:.3g} [{low:.3g}, {high:.3g}] | - |")
        lines.append("")
    return lines


def dc_coordination(rows: dict) -> list[dict]:
    """Per film and d_c, the d_c scan's mean coordination in the largest cluster at the
    scan's end and where T first falls below the asymptotic threshold (or at the
    continuation's end): each seed's value, the seed mean and its 95 % interval, and each
    seed's coordination against time (`seed_history`)."""
    records = []
    for film, film_rows in rows.items():
        for value in sorted({r["value"] for r in film_rows}):
            seeds = [r for r in film_rows if r["value"] == value and r["status"] != "failed"]
            at_end = [nan(r.get("coordination_at_t_end", r.get("coordination_final"))) for r in seeds]
            asymptotic = [nan(r.get("coordination_final")) for r in seeds]
            records.append({"film": film, "rupture_distance": value, "seeds": [r["seed"] for r in seeds],
                            "coordination_at_t_end": at_end,
                            "coordination_at_t_end_mean_ci": study.seed_interval(at_end),
                            "coordination_asymptotic": asymptotic,
                            "coordination_asymptotic_mean_ci": study.seed_interval(asymptotic),
                            "coordination_time_over_t0": [nan(r.get("coordination_final_time")) / r["t0_theory"]
                                                          for r in seeds],
                            "reached_threshold": [bool(r.get("coordination_final_reached_threshold"))
                                                  for r in seeds],
                            "history": [seed_history(r) for r in seeds]})
    return records


def seed_history(row: dict) -> dict:
    """One d_c scan run's mean coordination in the largest cluster per snapshot against
    t / t0, over the scan and, where it was continued, the continuation's later snapshots."""
    t = list(row["snapshot_time"])
    c = list(row["coordination_mean"])
    for later, value in zip(row.get("continued_snapshot_time") or [], row.get("continued_coordination_mean") or []):
        if later > t[-1]:
            t.append(later)
            c.append(value)
    return {"time_over_t0": [x / row["t0_theory"] for x in t], "coordination_mean": c}


def dc_table(records: list[dict], n: int, t_end: float, late_end: float,
             boundaries: str) -> tuple[list[str], list[str]]:
    """The coordination against d_c (`dc_coordination`: seed mean [95 % interval] per film
    and d_c) as report lines, and the failed check (DC_CHECK)."""
    from wetmd.analysis.run import ASYMPTOTIC_TEMPERATURE

    lines = [f"## Coordination in the largest cluster against d_c ({boundaries}, N = {n}, phi = 1.95 %, to "
             f"{t_end} t0, `wetmd scan` on Dask; runs whose T stays above {ASYMPTOTIC_TEMPERATURE} dE continued to "
             f"{late_end} t0; dc_coordination.png, dc_coordination.json)", "",
             f"| film | d_c | seeds | coordination at {t_end} t0 | coordination (asymptotic) | per seed | "
             f"T < {ASYMPTOTIC_TEMPERATURE} dE reached |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in records:
        lines.append(f"| {r['film']} | {r['rupture_distance']} | {len(r['seeds'])} | "
                     f"{_interval(r['coordination_at_t_end_mean_ci'])} | "
                     f"{_interval(r['coordination_asymptotic_mean_ci'])} | "
                     f"{', '.join(f'{c:.3g}' for c in r['coordination_asymptotic'])} | "
                     f"{sum(r['reached_threshold'])} of {len(r['seeds'])} |")
    thin = [(r["rupture_distance"], r["coordination_asymptotic_mean_ci"][0]) for r in records if r["film"] == "thin"]
    paper, tolerance, what = DC_CHECK
    ok = (len(thin) >= 2 and math.isfinite(thin[0][1]) and abs(thin[0][1] - paper) <= tolerance
          and thin[0][1] < thin[-1][1])
    lines += ["", f"{what}: at d_c = {thin[0][0]} ours {thin[0][1]:.3g} (tolerance {tolerance}), at d_c = "
              f"{thin[-1][0]} {thin[-1][1]:.3g}: {'pass' if ok else 'FAIL'}", ""] if thin else []
    return lines, [] if ok else ["coordination against d_c"]


def _interval(mean_interval) -> str:
    """The seed mean and its interval, or the one value where one seed gives no interval."""
    mean, (low, high) = mean_interval
    return f"{mean:.3g} [{low:.3g}, {high:.3g}]" if math.isfinite(low) and math.isfinite(high) else \
        f"{mean:.3g} (one seed)"


CROSS_CHECK_KEYS = ("cluster_count", "cluster_mass_mean", "largest_cluster_fraction", "coordination_mean")
CROSS_CHECK_EVERY = 5
"""Rows of the continuation's table: every fifth snapshot (0.5 t0)."""


def cross_check(entries: list[dict]) -> list[str]:
    """Report lines: the reference gas's cluster statistics per snapshot, both engines,
    and each engine's percolation and reach-across times, beside the seed-to-seed spread
    of the study's periodic MD runs at the N nearest 4000 (phi = 1.95 %, thin film)."""
    from wetmd.analysis.run import analyze_run

    paths = {engine: reference_paths(engine) for engine in ("ed", "md")}
    files = [path for pair in paths.values() for path in pair]
    if not all(path.exists() for path in files):
        return ["## Event-driven cross-check", "", f"Not found: the runs {', '.join(map(str, files))} "
                "(make the first two with `python validation/clustered/reference_gas.py`, then rerun this "
                "script).", ""]
    runs = {engine: [analyze_run(p) for p in pair] for engine, pair in paths.items()}
    t0 = runs["ed"][0].t0_theory
    end = T_END[0.0195]
    lines = ["## Event-driven cross-check: the reference gas, N = 4000, phi = 1.95 %, thin film, periodic, seed 1", "",
             f"Both engines from the same initial state to 3 t0 (the MD with the settings above), "
             f"each continued from its own last snapshot to {end:g} t0. Per snapshot, event-driven / MD:", "",
             "| t / t0 | " + " | ".join(CROSS_CHECK_KEYS) + " |", "|" + " --- |" * (len(CROSS_CHECK_KEYS) + 1)]
    rows = [(0, k) for k in range(len(runs["ed"][0].snapshot_time))]
    rows += [(1, k) for k in range(CROSS_CHECK_EVERY, len(runs["ed"][1].snapshot_time), CROSS_CHECK_EVERY)]
    for part, k in rows:
        ed, md = runs["ed"][part].series, runs["md"][part].series
        cells = [f"{getattr(ed, key)[k]:.4g} / {getattr(md, key)[k]:.4g}" for key in CROSS_CHECK_KEYS]
        lines.append(f"| {runs['ed'][part].snapshot_time[k] / t0:.2f} | " + " | ".join(cells) + " |")
    lines += ["", "| engine | percolation time / t0 (wrap-around) | reach-across time / t0 |", "| --- | --- | --- |"]
    for engine, (base, late) in runs.items():
        times = [next((t for t in (base.percolation_time, late.percolation_time) if t is not None), None),
                 next((t for t in (base.reach_across_time, late.reach_across_time) if t is not None), None)]
        cells = [f"{t / t0:.2f}" if t is not None else f"none by {end:g}" for t in times]
        lines.append(f"| {'event-driven' if engine == 'ed' else 'MD'} | {cells[0]} | {cells[1]} |")
    seeds = [e for e in entries if e["volume_fraction"] == 0.0195 and e["film"] == "thin"
             and e["boundaries"] == "periodic"]
    if seeds:
        e = min(seeds, key=lambda e: abs(e["n_particles"] - 4000))
        per_seed = [", ".join(f"{v:.2f}" if math.isfinite(v) else "none" for v in e[f"{key}_per_seed"])
                    for key in ("percolation_time_over_t0", "reach_across_time_over_t0")]
        lines.append(f"| MD, the study's {e['seeds']} seeds at N = {e['n_particles']} (other initial states) | "
                     f"{per_seed[0]} | {per_seed[1]} |")
    lines.append("")
    return lines


PAIR_TIMES = (3.0, 4.0, 5.0)
"""[t0]: the times of the engine pairs' largest-cluster fraction."""


def engine_pairs(pairs: list[tuple[dict, dict]], boundaries: str) -> list[str]:
    """Report lines: per seed, the MD run and the event-driven run from the same initial
    state (`--engine-pairs`), their wrap-around and reach-across times, the largest
    cluster's fraction at PAIR_TIMES and its coordination at the end."""
    if not pairs:
        return []
    n = pairs[0][0]["n_particles"]
    lines = [f"## Engine pairs: the MD and the event-driven engine from the same initial states ({boundaries}, "
             f"N = {n}, phi = 1.95 %, thin film, to {T_END[0.0195]:g} t0)", "",
             "| seed | engine | wrap-around / t0 | reach-across / t0 | largest fraction at "
             + " / ".join(f"{t:g}" for t in PAIR_TIMES) + " t0 | coordination at the end | T_rot / T_tr | "
             "run wall [s] |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for seed, pair in enumerate(pairs, start=1):
        for engine, s in zip(("MD", "event-driven"), pair):
            t0, times = s["t0_theory"], np.array(s["snapshot_time"]) / s["t0_theory"]
            end = s.get("continued_to_over_t0") or times[-1]
            when = [f"{s[key] / t0:.2f}" if s[key] is not None else f"none by {end:.0f}"
                    for key in ("percolation_time", "reach_across_time")]
            fractions = " / ".join(f"{s['largest_cluster_fraction'][int(np.argmin(abs(times - t)))]:.2f}"
                                   for t in PAIR_TIMES)
            lines.append(f"| {seed} | {engine} | {when[0]} | {when[1]} | {fractions} | "
                         f"{nan(s.get('coordination_final')):.3g} | {derived(s)['T_rot_over_T_tr']:.3g} | "
                         f"{s['wall_s']:.0f} |")
    return lines + [""]
