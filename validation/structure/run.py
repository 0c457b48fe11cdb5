"""Structure formation past t0: percolation, fractal aggregates, the size-distribution
collapse, the growth law and the largest cluster's two regimes (paper Figs. 4, 5, 8-16).

    python validation/structure/run.py [--n 32768] [--seeds 3] [--phi 0.0195,0.039]
        [--films thin,thick] [--extra N:PHI:FILM:SEEDS,...] [--dc-values 1.01,1.035,1.07]
        [--dc-n 2048] [--dc-t-end 6] [--dc-late-end 20] [--cross-check DIR] [--engine-pairs N:SEEDS]
        [--workers 2] [--runs DIR]

Each (phi, film, seed) is one MD run of the periodic gas from t = 0 to `T_END` t0 (past
the paper's percolation time), with the settings the clustered-regime study recommends
past t0 (the adaptive stiffness, the thin film's shell outside d_c), a snapshot every
0.1 t0. A run with no percolating cluster by then is continued from its last snapshot to
`LATE_END` t0 (`wetmd.runner.extend_run`): its percolation time comes from the
continuation, and its largest cluster is analysed at the continuation's end.
`wetmd.analysis.analyze_run` reads each run; per (phi, film, N) the seeds are
combined (mean, 95 % interval: Student's t over seeds, or the run's own interval for
one seed). `--extra` adds configurations (e.g. 4096:0.0195:thin:3, 32768:0.156:thin:3):
the same quantities at a second N, to show what is finite size, or at 15.6 %, where the
paper's Fig. 13 shows the largest cluster's D = 3 regime. The coordination against d_c
(Figs. 17-19) is a `wetmd scan` of capillary.rupture_distance on Dask for each film
(`--dc-values`, N = `--dc-n`, to `--dc-t-end` t0, phi = 1.95 %, the same MD settings;
`--dc-values ''` skips it); the thin film's runs whose T is still above 0.06 dE there
(the paper's asymptotic value is taken where T first falls below) are continued to
`--dc-late-end` t0.

The event-driven cross-check reads the reference gas of validation/clustered (N = 4000,
phi = 1.95 %, thin film, periodic, seed 1, both engines from t = 0 to 3 t0, made by
``python validation/clustered/reference_gas.py --runs DIR``; `--cross-check DIR`),
continues both engines from their own 3 t0 snapshots to T_END[0.0195] = 5 t0, the
study's run length at that phi, and compares the cluster statistics, MD against
event-driven, and each engine's percolation and reach-across times. `--engine-pairs N:SEEDS`
adds pairs at N particles (1.95 %, thin film): the MD study run of each seed and the
event-driven run from the same initial state, to 5 t0.

Writes report.json (a list, one entry per (phi, film, N)), report.md and structure.png
beside this file; exits 1 when a result at the study's N (`--n`) is outside its tolerance
of the paper's value (`CHECKS`). The other N's verdicts are reported beside them, to show
what is finite size, and do not set the exit status.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
T_END = {0.0195: 5.0, 0.039: 4.0, 0.156: 4.0}
"""Run length [t0] per volume fraction: past the paper's percolation time. At 15.6 % (the
volume fraction of Fig. 13 where the partial clusters' D = 3 is plain) the gas percolates
near 1.2 t0: only the largest cluster's checks apply there (`AGGREGATION_PHIS`)."""
LATE_END = {0.0195: 8.0}
"""[t0]: how far a run that has not percolated by T_END goes on, as a continuation from
its last snapshot (`wetmd.runner.extend_run`), so that every seed has a percolation time."""
LARGEST_CLUSTER_KEYS = ("fractal_dimension_partial_small", "fractal_dimension_partial_large", "fractal_dimension_box",
                        "fractal_dimension_box_large", "box_crossover_length", "partial_clusters", "box_counting")
"""The summary keys of the largest cluster at a run's last snapshot (Figs. 13-16)."""
SNAPSHOT_SPACING = 0.1
"""[t0] between snapshots: the resolution of the percolation time."""
MD = {"adaptive_stiffness": True, "thin_shell": "outside"}
COLLAPSE_WINDOW = (1.0, 2.0)
"""[t0]: the paper's scaling regime of N_m(t) (Fig. 11)."""

CHECKS = {
    # key: (paper value, tolerance, what the paper says); None: reported, not checked
    "percolation_time_over_t0": {0.0195: (4.0, 1.0, "Sec. IV with Fig. 10 (N = 1 048 576): t_c, when a spanning "
                                                    "cluster is first observed, about 4 t0"),
                                 0.039: (2.5, 1.0, "Fig. 8 (N = 262 144): the largest cluster leaves the "
                                                   "distribution at about 2.5 t0 (an earlier event than spanning)")},
    "fractal_dimension_rg": (2.0, 0.3, "Fig. 9: D_f about 2 for t0 < t < t_p"),
    "xi": (2.0, 0.5, "Fig. 12: n_cl ~ (t - t*)^-xi, xi about 2"),
    "collapse_scatter_ratio": (0.0, 0.5, "Fig. 11: N_m m^2 collapses on m / m_bar; scatter of the collapsed "
                                         "curves over that of N_m(m), at most 0.5"),
    "fractal_dimension_partial_small": (2.0, 0.4, "Fig. 13: partial clusters of the largest, D_f about 2 at small m"),
    "fractal_dimension_partial_large": (3.0, 0.4, "Fig. 13: about 3 at large m"),
    "fractal_dimension_box": (2.0, 0.4, "Figs. 15-16: box counting, about 2 below the crossover length"),
    "fractal_dimension_box_large": (3.0, 0.4, "Figs. 15-16: about 3 above it"),
}
DC_CHECK = (6.0, 1.0, "Fig. 19: the thin film's asymptotic coordination falls towards 6 as d_c -> d")
"""The thin film's mean coordination in the largest cluster at the smallest d_c: within
the tolerance of 6, and below its value at the largest d_c."""
AGGREGATION_PHIS = (0.0195, 0.039)
"""The volume fractions of the paper's aggregation results (Figs. 8-12), where the
percolation time, D_f, xi and the collapse are checked; elsewhere they are reported."""
AGGREGATION_CHECKS = ("percolation_time_over_t0", "fractal_dimension_rg", "xi", "collapse_scatter_ratio")
PARTIAL_REACH = 10.0
"""The partial clusters' D_f at large m is checked where the box is at least this many
box-counting crossover lengths L_c wide, and reported as out of reach elsewhere. At
15.6 %, N = 32768 (L = 13 L_c), the local slope of log m against log r_g is 3 (>= 2.95)
from r_g of 3.0-4.0 L_c to 0.40-0.42 L (three seeds), where a partial cluster (a ball
about its seed) starts to meet its own periodic images and its mass saturates: a box
under about 8.5 L_c leaves no D = 3 regime, one of 10 L_c a factor 1.2 in r_g."""
REPORTED = ("reach_across_time_over_t0", "fractal_dimension_rg_trend_range", "gamma_late", "box_crossover_length",
            "T_rot_over_T_tr_last_spread", "T_int_over_T_tr_last_spread", "largest_cluster_fraction_end",
            "coordination_final", "growth_t_star_over_t0")


def scene_of(n: int, phi: float, film: str, seed: int, t_end: float | None = None, boundaries: str = "periodic"):
    from wetmd.scene import Scene

    t_end = t_end or T_END[phi]
    return Scene.from_dict({
        "system": {"n_particles": n, "volume_fraction": phi, "seed": seed, "boundaries": boundaries},
        "capillary": {"film": film}, "md": MD,
        "run": {"t_end": t_end, "sample_interval": 0.02, "snapshots": round(t_end / SNAPSHOT_SPACING) + 1}})


def run_path(folder, engine: str, n: int, phi: float, film: str, seed: int, boundaries: str = "periodic") -> Path:
    """The study's file of one run; `boundaries` other than the study's "periodic"
    (validation/structure/boundaries.py) is named in it."""
    tag = "" if boundaries == "periodic" else f"-{boundaries}"
    return Path(folder) / f"{engine}-n{n}-phi{phi}-{film}{tag}-seed{seed}.h5md"


def continuation_path(path: Path, end: float) -> Path:
    """The file of `path`'s continuation to `end` [t0] (`continued`)."""
    return path.with_name(f"{path.stem}-to{end:g}t0{path.suffix}")


def with_continuation(path: Path) -> list[Path]:
    """`path` and, where it was made, its continuation to LATE_END (a 1.95 % run that had
    not wrapped around the box by T_END)."""
    late = continuation_path(path, LATE_END[0.0195])
    return [path] + ([late] if late.exists() else [])


def continued(path: Path, start: float, end: float) -> Path:
    """`path`'s continuation from its last snapshot at `start` to `end` [t0], a snapshot
    every SNAPSHOT_SPACING (made or reused by `wetmd.runner.extend_run`)."""
    from wetmd.runner import extend_run

    late = continuation_path(path, end)
    snapshots = round((end - start) / SNAPSHOT_SPACING) + 1
    what = extend_run(path, late, [f"run.t_end={end}", f"run.snapshots={snapshots}"])
    print(f"structure: {late.name}: {what}", flush=True)
    return late


def run_one(job, engine: str = "md", boundaries: str = "periodic"):
    """One run of `engine` (reused when complete, resumed when killed) and its summary.
    The same scene gives both engines the same seeded initial state. Only the MD's runs
    are continued past T_END: the event-driven engine's would cost hours. `boundaries`:
    "periodic" (the study's) or "walls-z" (validation/structure/boundaries.py)."""
    from wetmd.analysis.run import analyze_run
    from wetmd.io.h5md import RunFile
    from wetmd.runner import ensure_run

    n, phi, film, seed, folder = job
    path = run_path(folder, engine, n, phi, film, seed, boundaries)
    start = time.perf_counter()
    try:
        what = ensure_run(scene_of(n, phi, film, seed, boundaries=boundaries), engine, path)
    except Exception:
        import traceback

        print(f"structure: {path.name} failed:\n{traceback.format_exc()}", flush=True)
        raise
    with RunFile(path) as run:
        wall = float(run.metadata["wall_time"])
    print(f"structure: {path.name}: {what} ({time.perf_counter() - start:.0f} s here, run wall {wall:.0f} s)",
          flush=True)
    summary = analyze_run(path)
    summary["wall_s"] = wall
    summary["continued_to_over_t0"] = None
    if summary["percolation_time"] is None and phi in LATE_END and engine == "md":
        late = continued(path, T_END[phi], LATE_END[phi])
        later = analyze_run(late)
        with RunFile(late) as run:
            summary["continuation_wall_s"] = float(run.metadata["wall_time"])
        summary["continued_to_over_t0"] = LATE_END[phi]
        for key in ("percolation_time", "reach_across_time"):
            summary[key] = summary[key] if summary[key] is not None else later[key]
        # the largest cluster's structure at the continuation's end, as for the runs that percolated
        for key in LARGEST_CLUSTER_KEYS:
            summary[key] = later.get(key)
        summary["largest_cluster_fraction_continued"] = later["largest_cluster_fraction"][-1]
    return (n, phi, film, seed), summary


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
    perc = summary["percolation_time"]
    t_star = summary.get("growth_t_star")
    # the last snapshot where the largest cluster holds under half the particles (the growth
    # fit's limit): past it the clusters left are too few for a temperature (one cluster of
    # all: V = 0, T_tr = 0)
    spread = [k for k, f in enumerate(summary["largest_cluster_fraction"]) if f < LARGEST_FRACTION_LIMIT]
    before = spread[-1] if spread else 0
    return {
        "percolation_time_over_t0": perc / t0 if perc is not None else math.nan,
        # the weaker criterion: a cluster whose spheres cover the box's width, loop or not
        "reach_across_time_over_t0": _nan(summary["reach_across_time"]) / t0,
        "fractal_dimension_rg": _nan(summary["fractal_dimension_rg"]),
        "fractal_dimension_rg_ci": [_nan(v) for v in summary["fractal_dimension_rg_ci"]],
        "xi": _nan(summary.get("growth_exponent")),
        "xi_ci": [_nan(v) for v in summary.get("growth_exponent_ci", [None, None])],
        "growth_t_star_over_t0": _nan(t_star) / t0 if t_star is not None else math.nan,
        "collapse_scatter_ratio": collapse_scatter_ratio(summary, t0),
        "fractal_dimension_partial_small": _nan(summary.get("fractal_dimension_partial_small")),
        "fractal_dimension_partial_large": _nan(summary.get("fractal_dimension_partial_large")),
        "fractal_dimension_box": _nan(summary.get("fractal_dimension_box")),
        "fractal_dimension_box_large": _nan(summary.get("fractal_dimension_box_large")),
        "box_crossover_length": _nan(summary.get("box_crossover_length")),
        "fractal_dimension_rg_trend_range": _trend_range(summary.get("fractal_dimension_rg_trend", [])),
        "gamma_late": _nan(summary["gamma_late"]),
        "percolated": perc is not None,
        "continued": summary.get("continued_to_over_t0") is not None,
        "T_rot_over_T_tr_last_spread": _ratio(summary["T_rot"][before], summary["T_tr"][before]),
        "T_int_over_T_tr_last_spread": _ratio(summary["T_int"][before], summary["T_tr"][before]),
        "largest_cluster_fraction_end": summary.get("largest_cluster_fraction_continued",
                                                    summary["largest_cluster_fraction"][-1]),
        "coordination_final": _nan(summary.get("coordination_final")),
    }


def _nan(value):
    return math.nan if value is None else float(value)


def _trend_range(trend) -> float:
    """max - min of the windowed D_f (`fractal_dimension_rg_trend`): 0 for no trend in time."""
    values = [w[2] for w in trend if w[2] is not None]
    return max(values) - min(values) if len(values) >= 2 else math.nan


def _ratio(a, b):
    """a / b, NaN where either is missing or b is 0 (no cluster left outside the percolating one)."""
    a, b = _nan(a), _nan(b)
    return a / b if math.isfinite(b) and b != 0 else math.nan


def combine(values: list[float], own_interval=None) -> tuple[float, list[float]]:
    """(mean, 95 % interval) over seeds: Student's t for two or more finite values; for one,
    the run's own interval if it has one."""
    from scipy.stats import t as student

    v = np.array([x for x in values if math.isfinite(x)])
    if len(v) == 0:
        return math.nan, [math.nan, math.nan]
    if len(v) == 1:
        return float(v[0]), list(own_interval) if own_interval is not None else [math.nan, math.nan]
    half = student.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v))
    return float(v.mean()), [float(v.mean() - half), float(v.mean() + half)]


def entry(key: tuple, runs: list[dict]) -> dict:
    """The report entry of one (phi, film, N) from its seeds' summaries."""
    n, phi, film = key
    quantities = [derived(s) for s in runs]
    out = {"n_particles": n, "volume_fraction": phi, "film": film, "seeds": len(runs),
           "t_end_over_t0": T_END[phi], "wall_s_per_run": float(np.mean([s["wall_s"] for s in runs])),
           "largest_cluster_fraction": {
               "time_over_t0": (np.array(runs[0]["snapshot_time"]) / runs[0]["t0_theory"]).tolist(),
               "fraction": np.mean([s["largest_cluster_fraction"] for s in runs], axis=0).tolist()}}
    own = {"fractal_dimension_rg": "fractal_dimension_rg_ci", "xi": "xi_ci"}
    for name in list(CHECKS) + list(REPORTED):
        mean, interval = combine([q[name] for q in quantities],
                                 quantities[0][own[name]] if name in own and len(quantities) == 1 else None)
        out[name] = mean
        out[f"{name}_interval"] = interval
        out[f"{name}_per_seed"] = [q[name] for q in quantities]
    out["fractal_dimension_rg_ci"] = out["fractal_dimension_rg_interval"]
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


def box_widths_over_crossover(out: dict) -> float:
    """L / L_c: the box's edge over the seed-mean box-counting crossover length."""
    length = scene_of(out["n_particles"], out["volume_fraction"], out["film"], 1).box_length
    return length / out["box_crossover_length"]


def within(name: str, ours: float, spec) -> bool:
    """Whether `ours` meets check `name` of `spec` (`check_of`): |ours - paper| <= tolerance
    (the collapse ratio: ours <= tolerance); a value not measured (NaN) does not."""
    paper, tolerance, _ = spec
    return math.isfinite(ours) and (ours <= tolerance if name == "collapse_scatter_ratio"
                                    else abs(ours - paper) <= tolerance)


def verdicts(out: dict) -> dict:
    """Per checked quantity: pass when |ours - paper| <= tolerance (the collapse ratio:
    ours <= tolerance); a quantity the run could not measure fails, and so does the
    percolation time unless every seed percolated. "reported" where the paper gives no
    value at this phi; the partial clusters' large-m D_f is "out of reach" where the box is
    under PARTIAL_REACH crossover lengths wide."""
    result = {}
    for name in CHECKS:
        spec = check_of(name, out["volume_fraction"])
        if spec is None:
            result[name] = "reported"
            continue
        result[name] = "pass" if within(name, out[name], spec) else "FAIL"
    if result["percolation_time_over_t0"] == "pass" and out["seeds_percolated"] < out["seeds"]:
        result["percolation_time_over_t0"] = "FAIL"
    widths = box_widths_over_crossover(out)
    if not widths >= PARTIAL_REACH:  # NaN (no crossover) included
        result["fractal_dimension_partial_large"] = f"out of reach (L = {widths:.1f} L_c)"
    return result


def dc_scan(args) -> dict:
    """Per film, the `wetmd.scan.scan` rows of capillary.rupture_distance (the scan under
    `--runs`; its tables and figures copied to dc_scan-FILM/ beside this file)."""
    import shutil

    from wetmd.scan import scan

    rows = {}
    for film in ("thin", "thick"):
        scene = scene_of(args.dc_n, 0.0195, film, 1, t_end=args.dc_t_end)
        folder = Path(args.runs) / f"dc_scan-{film}"
        rows[film] = scan(scene, "capillary.rupture_distance", args.dc_values.split(","), folder, engine="md",
                          workers=args.workers)
        (HERE / folder.name).mkdir(exist_ok=True)
        for name in ("scan.md", "scan.csv", "scan.json", "scan.png", "coordination_time.png"):
            if (folder / name).exists():
                shutil.copy(folder / name, HERE / folder.name / name)
    cold = [r for r in rows["thin"] if r["status"] != "failed" and not r.get("coordination_final_reached_threshold")]
    if cold and args.dc_late_end > args.dc_t_end:
        with ProcessPoolExecutor(args.workers) as pool:
            later = pool.map(continued_coordination, [(r["file"], args.dc_t_end, args.dc_late_end) for r in cold])
            for r, late in zip(cold, later):
                r["coordination_at_t_end"] = r["coordination_final"]
                r.update(late)
    return rows


def continued_coordination(job) -> dict:
    """A thin-film d_c scan run whose T stayed above ASYMPTOTIC_TEMPERATURE, continued
    (`continued`): its coordination where T first falls below, or at the continuation's end."""
    from wetmd.analysis.run import analyze_run

    path, start, end = job
    summary = analyze_run(continued(Path(path), start, end))
    keys = ("coordination_final", "coordination_final_time", "coordination_final_reached_threshold")
    return {key: summary.get(key) for key in keys} | {"continued_to_over_t0": end}


def dc_table(rows: dict, args) -> tuple[list[str], list[str]]:
    """The coordination against d_c as report lines, and the failed check (DC_CHECK)."""
    from wetmd.analysis.run import ASYMPTOTIC_TEMPERATURE

    lines = [f"## Coordination in the largest cluster against d_c (N = {args.dc_n}, phi = 1.95 %, to "
             f"{args.dc_t_end} t0, `wetmd scan` on Dask; the thin film's runs whose T stays above "
             f"{ASYMPTOTIC_TEMPERATURE} dE continued to {args.dc_late_end} t0)", "",
             f"| film | d_c | coordination at {args.dc_t_end} t0 | coordination (asymptotic) | at t / t0 | "
             f"T < {ASYMPTOTIC_TEMPERATURE} dE reached | status |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for film, film_rows in rows.items():
        for r in film_rows:
            t0 = r.get("t0_theory") or math.nan
            at = r.get("coordination_final_time")
            first = r.get("coordination_at_t_end", r.get("coordination_final"))
            lines.append(f"| {film} | {r['value']} | {_nan(first):.3g} | {_nan(r.get('coordination_final')):.3g} | "
                         f"{_nan(at) / t0:.2f} | {r.get('coordination_final_reached_threshold')} | {r['status']} |")
    thin = sorted((float(r["value"]), _nan(r.get("coordination_final"))) for r in rows["thin"])
    paper, tolerance, what = DC_CHECK
    ok = (len(thin) >= 2 and math.isfinite(thin[0][1]) and abs(thin[0][1] - paper) <= tolerance
          and thin[0][1] < thin[-1][1])
    lines += ["", f"{what}: at d_c = {thin[0][0]} ours {thin[0][1]:.3g} (tolerance {tolerance}), at d_c = "
              f"{thin[-1][0]} {thin[-1][1]:.3g}: {'pass' if ok else 'FAIL'}", ""]
    return lines, [] if ok else ["coordination against d_c"]


CROSS_CHECK_KEYS = ("cluster_count", "cluster_mass_mean", "largest_cluster_fraction", "coordination_mean")
CROSS_CHECK_START = 3.0
"""[t0]: the end of the reference gas's runs (validation/clustered/reference_gas.py); the
cross-check continues both to T_END[0.0195], the study's run length at that phi."""
CROSS_CHECK_EVERY = 5
"""Rows of the continuation's table: every fifth snapshot (0.5 t0)."""


def reference_paths(folder: str, engine: str) -> tuple[Path, Path]:
    """The reference gas's run of `engine` and its continuation to T_END[0.0195]."""
    base = Path(folder) / f"{engine}-4000.h5md"
    return base, continuation_path(base, T_END[0.0195])


def extend_reference(job) -> str:
    """Continue the reference gas's run of one engine to T_END[0.0195] (`continued`)."""
    folder, engine = job
    return continued(reference_paths(folder, engine)[0], CROSS_CHECK_START, T_END[0.0195]).name


def cross_check(folder: str, entries: list[dict]) -> list[str]:
    """Report lines: the reference gas's cluster statistics per snapshot, both engines,
    and each engine's percolation and reach-across times, beside the seed-to-seed spread
    of the study's MD runs at the N nearest 4000 (phi = 1.95 %, thin film) in `entries`."""
    from wetmd.analysis.run import analyze_run

    paths = {engine: reference_paths(folder, engine) for engine in ("ed", "md")}
    files = [path for pair in paths.values() for path in pair]
    if not all(path.exists() for path in files):
        return ["## Event-driven cross-check", "", f"Not found: the runs {', '.join(map(str, files))} "
                "(make the first two with `python validation/clustered/reference_gas.py`, then rerun this "
                "script with --cross-check DIR).", ""]
    runs = {engine: [analyze_run(p) for p in pair] for engine, pair in paths.items()}
    t0 = runs["ed"][0]["t0_theory"]
    end = T_END[0.0195]
    lines = ["## Event-driven cross-check: the reference gas, N = 4000, phi = 1.95 %, thin film, seed 1", "",
             f"Both engines from the same initial state to {CROSS_CHECK_START:g} t0 (the MD with the settings above), "
             f"each continued from its own last snapshot to {end:g} t0. Per snapshot, event-driven / MD:", "",
             "| t / t0 | " + " | ".join(CROSS_CHECK_KEYS) + " |", "|" + " --- |" * (len(CROSS_CHECK_KEYS) + 1)]
    rows = [(0, k) for k in range(len(runs["ed"][0]["snapshot_time"]))]
    rows += [(1, k) for k in range(CROSS_CHECK_EVERY, len(runs["ed"][1]["snapshot_time"]), CROSS_CHECK_EVERY)]
    for part, k in rows:
        cells = [f"{runs['ed'][part][key][k]:.4g} / {runs['md'][part][key][k]:.4g}" for key in CROSS_CHECK_KEYS]
        lines.append(f"| {runs['ed'][part]['snapshot_time'][k] / t0:.2f} | " + " | ".join(cells) + " |")
    lines += ["", "| engine | percolation time / t0 (wrap-around) | reach-across time / t0 |", "| --- | --- | --- |"]
    for engine, (base, late) in runs.items():
        times = [next((s[key] for s in (base, late) if s[key] is not None), None)
                 for key in ("percolation_time", "reach_across_time")]
        cells = [f"{t / t0:.2f}" if t is not None else f"none by {end:g}" for t in times]
        lines.append(f"| {'event-driven' if engine == 'ed' else 'MD'} | {cells[0]} | {cells[1]} |")
    seeds = [e for e in entries if e["volume_fraction"] == 0.0195 and e["film"] == "thin"]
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


def engine_pairs(pairs: list[tuple[dict, dict]]) -> list[str]:
    """Report lines: per seed, the MD run and the event-driven run from the same initial
    state (`--engine-pairs`), their wrap-around and reach-across times, the largest
    cluster's fraction at PAIR_TIMES and its coordination at the end."""
    if not pairs:
        return []
    n = pairs[0][0]["n_particles"]
    lines = [f"## Engine pairs: the MD and the event-driven engine from the same initial states (N = {n}, "
             f"phi = 1.95 %, thin film, to {T_END[0.0195]:g} t0)", "",
             "| seed | engine | wrap-around / t0 | reach-across / t0 | largest fraction at "
             + " / ".join(f"{t:g}" for t in PAIR_TIMES) + " t0 | coordination at the end | run wall [s] |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for seed, pair in enumerate(pairs, start=1):
        for engine, s in zip(("MD", "event-driven"), pair):
            t0, times = s["t0_theory"], np.array(s["snapshot_time"]) / s["t0_theory"]
            end = s.get("continued_to_over_t0") or times[-1]
            when = [f"{s[key] / t0:.2f}" if s[key] is not None else f"none by {end:.0f}"
                    for key in ("percolation_time", "reach_across_time")]
            fractions = " / ".join(f"{s['largest_cluster_fraction'][int(np.argmin(abs(times - t)))]:.2f}"
                                   for t in PAIR_TIMES)
            lines.append(f"| {seed} | {engine} | {when[0]} | {when[1]} | {fractions} | "
                         f"{_nan(s.get('coordination_final')):.3g} | {s['wall_s']:.0f} |")
    return lines + [""]


def figure(entries, summaries, path):
    import matplotlib

    from wetmd.analysis.growth import COLLAPSE_BINS, binned_distribution

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ((perc, growth, collapse), (partition, partial, boxes)) = plt.subplots(2, 3, figsize=(18, 9))
    for k, e in enumerate(entries):
        label = f"phi {e['volume_fraction']:.2%} {e['film']} N {e['n_particles']}"
        perc.plot(e["largest_cluster_fraction"]["time_over_t0"], e["largest_cluster_fraction"]["fraction"],
                  color=f"C{k}", label=label)
        s = summaries[(e["n_particles"], e["volume_fraction"], e["film"])][0]
        t0 = s["t0_theory"]
        t = np.array(s["snapshot_time"]) / t0
        t_star = e["growth_t_star_over_t0"] if math.isfinite(e["growth_t_star_over_t0"]) else 0.0
        later = t > max(t_star, 0.0) + 1e-9
        growth.loglog(t[later] - t_star, np.array(s["cluster_count"])[later], "o-", ms=2, color=f"C{k}",
                      label=f"{label}: xi {e['xi']:.2f}")
    perc.set(xlabel="t / t0", ylabel="largest cluster / N", title="largest-cluster fraction (seed mean)")
    perc.legend(fontsize=7)
    growth.set(xlabel="(t - t*) / t0", ylabel="clusters n_cl", title="growth law (first seed)")
    growth.legend(fontsize=7)
    first = max(entries, key=lambda e: (e["volume_fraction"] == entries[0]["volume_fraction"], e["n_particles"]))
    s = summaries[(first["n_particles"], first["volume_fraction"], first["film"])][0]
    t0, n = s["t0_theory"], s["n_particles"]
    edges = 10.0 ** np.linspace(0.0, math.log10(n + 1), COLLAPSE_BINS + 1)
    for k, t in enumerate(s["snapshot_time"]):
        if COLLAPSE_WINDOW[0] <= t / t0 <= COLLAPSE_WINDOW[1] and not s["percolating"][k]:
            bins = binned_distribution(s["size_distributions"][k], edges, n)
            m, density = np.array([b[1] for b in bins]), np.array([b[2] for b in bins])
            collapse.loglog(m / s["cluster_mass_mean"][k], density * m**2, "o-", ms=3, label=f"{t / t0:.1f} t0")
    collapse.set(xlabel="m / m_bar", ylabel="N_m m^2 / N (log bins of m)",
                 title=f"collapse, phi {first['volume_fraction']:.2%} {first['film']} N {first['n_particles']} "
                       "(first seed)")
    collapse.legend(fontsize=6, ncol=2)
    t = np.array(s["snapshot_time"]) / t0
    for key in ("T_tr", "T_rot", "T_int"):
        partition.semilogy(t, [np.nan if v is None or v <= 0 else v for v in s[key]], "o-", ms=2, label=key)
    partition.set(xlabel="t / t0", ylabel="T [dE]", title="energy partition (Fig. 5), same run")
    partition.legend(fontsize=7)
    largest_cluster_panels(entries, summaries, partial, boxes)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def largest_cluster_panels(entries, summaries, partial, boxes):
    """Figs. 13 and 15 of the first seed of each thin-film (phi, N): r_g of the partial clusters
    against their mass, and the box count against the box edge, each over the mass of the
    largest cluster, with guides of D = 2 and 3."""
    for k, e in enumerate(entries):
        s = summaries[(e["n_particles"], e["volume_fraction"], e["film"])][0]
        if "partial_clusters" not in s or e["film"] != "thin":
            continue
        label = f"phi {e['volume_fraction']:.2%} {e['film']} N {e['n_particles']}"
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


def markdown(entries, command, commit, version, wall) -> list[str]:
    lines = ["# Structure formation past t0", "",
             f"`{command}`; commit {commit}, wetmd {version}; {wall / 60:.0f} min wall here. MD, periodic, "
             f"adaptive stiffness, thin-film shell outside d_c. Ours: seed mean [95 % interval].", ""]
    for e in entries:
        lines += [f"## phi = {e['volume_fraction']:.2%}, {e['film']} film, N = {e['n_particles']}, "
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


def main(argv=None):
    from wetmd import __version__
    from wetmd.provenance import source_commit

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=32768)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--phi", default="0.0195,0.039")
    parser.add_argument("--films", default="thin,thick")
    parser.add_argument("--extra", default="",
                        help="more configurations, N:PHI:FILM:SEEDS,... (one given above: its number of seeds)")
    parser.add_argument("--dc-values", default="1.01,1.035,1.07")
    parser.add_argument("--dc-n", type=int, default=2048)
    parser.add_argument("--dc-t-end", type=float, default=6.0)
    parser.add_argument("--dc-late-end", type=float, default=20.0,
                        help="[t0] continue the thin-film scan runs whose T stays above 0.06 dE to here")
    parser.add_argument("--runs", default="/tmp/wetmd-validation/structure")
    parser.add_argument("--cross-check", default="/tmp/accept",
                        help="the runs of validation/clustered/reference_gas.py")
    parser.add_argument("--engine-pairs", default="", metavar="N:SEEDS",
                        help="also run the event-driven engine from the MD's initial states at phi = 1.95 %%, "
                             "thin film, N particles, seeds 1..SEEDS (hours each past t0)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    phis = [float(p) for p in args.phi.split(",")]
    unknown = [p for p in phis if p not in T_END]
    if unknown:
        parser.error(f"--phi {unknown}: run lengths are set for {sorted(T_END)} only")
    if args.n < 2 or args.seeds < 1:
        parser.error(f"--n {args.n} / --seeds {args.seeds}: at least 2 particles and 1 seed")
    Path(args.runs).mkdir(parents=True, exist_ok=True)
    seeds_of = {(args.n, phi, film): args.seeds for phi in phis for film in args.films.split(",")}
    for item in filter(None, args.extra.split(",")):
        try:
            n, phi, film, seeds = item.split(":")
            n, phi, seeds = int(n), float(phi), int(seeds)
        except ValueError:
            parser.error(f"--extra {item!r}: expected N:PHI:FILM:SEEDS, e.g. 32768:0.0195:thin:1")
        if phi not in T_END or film not in ("thin", "thick") or n < 2 or seeds < 1:
            parser.error(f"--extra {item!r}: phi must be one of {sorted(T_END)}, film thin or thick, "
                         "N at least 2, seeds at least 1")
        seeds_of[(n, phi, film)] = seeds  # an --extra of a configuration above sets its seeds
    pair_jobs = []
    if args.engine_pairs:
        try:
            n, seeds = (int(v) for v in args.engine_pairs.split(":"))
        except ValueError:
            parser.error(f"--engine-pairs {args.engine_pairs!r}: expected N:SEEDS, e.g. 2000:1")
        if n < 2 or seeds < 1:
            parser.error(f"--engine-pairs {args.engine_pairs!r}: N at least 2, seeds at least 1")
        pair_jobs = [(n, 0.0195, "thin", seed, args.runs) for seed in range(1, seeds + 1)]
    keys = list(seeds_of)
    jobs = [(*key, seed, args.runs) for key in keys for seed in range(1, seeds_of[key] + 1)]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        # the event-driven continuation first: the longest job
        reference = [pool.submit(extend_reference, (args.cross_check, engine)) for engine in ("ed", "md")
                     if reference_paths(args.cross_check, engine)[0].exists()]
        event_driven = [pool.submit(run_one, job, "ed") for job in pair_jobs]
        md_of_pairs = [pool.submit(run_one, job) for job in pair_jobs]
        results = list(pool.map(run_one, jobs))
        pairs = [(md.result()[1], ed.result()[1]) for md, ed in zip(md_of_pairs, event_driven)]
        for job in reference:
            job.result()
    summaries = {key: [s for (n, phi, film, _), s in results if (n, phi, film) == key] for key in keys}
    entries = [entry(key, summaries[key]) for key in keys]
    commit = source_commit(HERE)
    command = "python validation/structure/run.py " + " ".join(argv if argv is not None else [])
    for e in entries:
        e.update(commit=commit, version=__version__,
                 scene=scene_of(e["n_particles"], e["volume_fraction"], e["film"], 1).to_dict())
    dc_rows = dc_scan(args) if args.dc_values else []
    (HERE / "report.json").write_text(json.dumps(entries, indent=1, default=float) + "\n")
    figure(entries, summaries, HERE / "structure.png")
    lines = markdown(entries, command.strip(), commit, __version__, time.perf_counter() - start)
    # the study's N sets the exit status; the --extra entries show what is finite size
    failed, finite_size = [], []
    for e in entries:
        for name, verdict in e["verdicts"].items():
            if verdict == "FAIL":
                (failed if e["n_particles"] == args.n else finite_size).append(
                    f"{e['volume_fraction']}/{e['film']}/{e['n_particles']}: {name}")
    lines += cross_check(args.cross_check, entries)
    lines += engine_pairs(pairs)
    if dc_rows:
        dc_lines, dc_failed = dc_table(dc_rows, args)
        lines += dc_lines
        failed += dc_failed
    if finite_size:
        lines.append(f"Outside the tolerance at the other N (shown for what is finite size; they do not set the "
                     f"exit status): {', '.join(finite_size)}.")
    lines.append(f"Failed at N = {args.n}: {', '.join(failed)}." if failed else f"Every check passed at N = {args.n}.")
    (HERE / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(__import__("sys").argv[1:]))
