"""Work-precision of the MD: run time against error, measured against the event-driven reference.

    python validation/work_precision/run.py [--t-end 3.0] [--films thin,thick]
        [--thin-points all] [--thick-points 0,1,2,3,4,6] [--workers 1] [--out DIR]

For each film, the reference is the event-driven engine's runs of the full-MD study's set
past t0 (validation/full_md, SETS["past-t0"]: the default scene at N = 2000, d_c = 1.07,
seeds 1-3, to 3 t0, a sample every 0.01 t0), read up to --t-end (by default all of it: the
dilute gas and the clustered one). MD runs from seed 1's
initial state sweep the accuracy knobs around the defaults (POINTS: the step, the adaptive
core, the square-well laws' two forms, the realistic laws at their own steps, float32,
the skin). Per point: wall time per unit simulated time (cost) and three errors, each
beside the noise of the same statistic among the event-driven runs:

* rms of T_md / T_ref - 1 over the sample times, T_ref the mean of the event-driven seeds
  2..K. Its noise floor is the same statistic for each event-driven seed against the mean
  of the other K - 1 seeds (rms over seeds): a faithful MD sits on the floor.
* t0 fitted to T_md against t0 fitted to the mean event-driven curve (noise: the spread of
  t0 among the seeds).
* ruptures per particle at t_end against the mean of seeds 2..K (noise: their spread).

Every run lies in a run cache (the event-driven ones and the points that are full_md's
seed-1 law runs in full_md's, the other points in "work_precision"), reused when
complete and resumed when killed. Writes report.json,
report.md and work_precision.png (errors against cost, Pareto fronts) to --out (default:
this folder).
"""

from __future__ import annotations

import argparse
import importlib.util
from concurrent.futures import ProcessPoolExecutor
from functools import lru_cache
from pathlib import Path

import numpy as np

from wetmd import study
from wetmd.analysis.cooling import fit_t0
from wetmd.errors import SimulationError
from wetmd.md.model import MDModel

HERE = Path(__file__).parent
STUDY = "work_precision"
POINTS = [  # (label, md keys, steps per core contact: None for the law's default)
    ("default: well law, adaptive core, t_c/30", {}, None),
    ("well, t_c/15", {}, 15),
    ("well, t_c/60", {}, 60),
    ("well, core fixed at k = 1.25e5", {"adaptive_stiffness": False}, None),
    ("shell law, t_c/120 (its default)", {"force_law": "shell"}, None),
    ("shell law, t_c/30", {"force_law": "shell"}, 30),
    ("constant law, t_c/30", {"force_law": "constant"}, None),
    ("willett law, t_c/120", {"force_law": "willett"}, None),
    ("rabinovich law, t_c/120", {"force_law": "rabinovich"}, None),
    ("float32", {"precision": "float32"}, None),
    ("skin 0.6", {"skin": 0.6}, None),
]
EARLY = 0.5  # t0 is fitted on t <= EARLY * t0 (theory)
SQUARE_WELL_LAWS = ("well", "shell")
"""The laws that model the event-driven square well: their differences from it are errors."""


@lru_cache(maxsize=None)
def full_md():
    """validation/full_md/run.py as a module (loaded once per process): its event-driven
    runs past t0 are the reference."""
    spec = importlib.util.spec_from_file_location("full_md_run", HERE.parent / "full_md" / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def reference_runs(film: str):
    """(N, d_c, seeds, t_end [t0]) of the full-MD study's set past t0 for `film`."""
    n, t_end, cases = full_md().SETS["past-t0"]
    dc = next(dc for f, dc in cases if f == film)
    return n, dc, (1, 2, 3), t_end


def curve(path, t_end: float):
    """Sample times [time], T [energy] and rupture counts of a run file, for 0 < t <= t_end."""
    from wetmd.io.h5md import RunFile

    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        _, ruptures = run.observable("rupture_count")
    keep = (t > 0) & (t <= t_end * (1 + 1e-6))  # the MD samples at its steps: within rounding of t_end
    return t[keep], temperature[keep], np.asarray(ruptures, dtype=float)[keep]


def point_scene(film: str, index: int, t_end: float):
    """The scene of POINTS[index] for `film`: the reference's seed-1 scene with the point's
    MD keys, to `t_end` t0."""
    module = full_md()
    n, dc, _, _ = reference_runs(film)
    _, md, steps = POINTS[index]
    scene = module.scene_of(n, film, dc, 1, t_end).replace(md=md)
    if steps is not None:
        scene = scene.replace(md={"dt": MDModel.of(scene).contact_time / steps})
    return scene


def point_path(film: str, index: int, t_end: float, scene) -> Path:
    """The run file of a point: the full-MD study's seed-1 run where the point is one of its
    law runs (the same scene), else one in this study's run cache."""
    module = full_md()
    n, dc, _, _ = reference_runs(film)
    law = scene["md"]["force_law"]
    if module.scene_of(n, film, dc, 1, t_end, law).to_dict() == scene.to_dict():
        return module.run_path(n, film, dc, 1, law, t_end)
    return study.runs_folder(STUDY) / f"{film}-point{index}-to{t_end:g}t0.h5md"


def run_point(job) -> dict:
    """Make or reuse one MD point's run; its status, step, cost and curve."""
    film, index, t_end = job
    scene = point_scene(film, index, t_end)
    path = point_path(film, index, t_end, scene)
    row = {"label": POINTS[index][0], "force_law": scene["md"]["force_law"], "dt": MDModel.of(scene).dt}
    try:
        study.ensure(scene, "md", path, label=f"work_precision {film} point {index}")
    except SimulationError as err:  # a knob that breaks the run (a core too soft) is a result
        return {**row, "status": f"failed: {err}"}
    t, temperature, ruptures = curve(path, t_end * scene.t0)
    return {**row, "status": "ok", "wall_s_per_time": study.wall_time(path) / t[-1], "time": t,
            "temperature": temperature, "ruptures": ruptures}


def reference_run(job) -> dict:
    """Make or reuse one event-driven reference run (full_md's); its curve and cost."""
    film, seed = job
    module = full_md()
    n, dc, _, t_end = reference_runs(film)
    _, result = module.one((n, film, dc, seed, t_end, None))
    path = module.run_path(n, film, dc, seed, None, t_end)
    return {"wall_s_per_time": result["wall_s"] / result["time"][-1], "path": str(path)}


def rms_dev(temps, reference):
    """rms over the sample times of temps / reference - 1."""
    return float(np.sqrt(np.mean((temps / reference - 1.0) ** 2)))


def reference(times, ed_t, ed_r, n, t_fit, t_init):
    """The event-driven reference: curves, noise floors of each error (seed 1 is the MD's)."""
    k = len(ed_t)
    others = [np.delete(ed_t, i, axis=0).mean(axis=0) for i in range(k)]
    t0s = [fit_t0(times, t, t_init, t_fit) for t in ed_t]
    return {
        "T_ref": ed_t[1:].mean(axis=0),
        "ruptures_ref": float(ed_r[1:, -1].mean()),
        "t0_ed": fit_t0(times, ed_t.mean(axis=0), t_init, t_fit),
        "noise_rms_dev_T": float(np.sqrt(np.mean([rms_dev(ed_t[i], others[i]) ** 2 for i in range(k)]))),
        "noise_t0_rel": float(np.std(t0s, ddof=1) / np.mean(t0s)),
        "noise_ruptures_per_particle": float(np.std(ed_r[:, -1], ddof=1) / n),
    }


def pareto(cost, error):
    """Indices of the points no other point beats in both cost and error, by cost."""
    order = np.argsort(cost)
    front, best = [], np.inf
    for i in order:
        if error[i] < best:
            front.append(int(i))
            best = error[i]
    return front


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=3.0, help="[t0], at most the reference's 3")
    parser.add_argument("--films", default="thin,thick")
    parser.add_argument("--thin-points", default="all", help="indices into POINTS run for the thin film")
    parser.add_argument("--thick-points", default="0,1,2,3,4,6", help="indices into POINTS run for the thick film")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", default=str(HERE), help="folder of the report")
    args = parser.parse_args(argv)
    films = study.listed(parser, "--films", args.films, ("thin", "thick"))
    chosen = {}
    for film in films:
        points = args.thin_points if film == "thin" else args.thick_points
        chosen[film] = list(range(len(POINTS))) if points == "all" else [int(i) for i in points.split(",")]
        if not all(0 <= i < len(POINTS) for i in chosen[film]):
            parser.error(f"--{film}-points {points!r}: indices 0..{len(POINTS) - 1} into POINTS")
    reference_end = reference_runs("thin")[3]
    if not 0 < args.t_end <= reference_end:
        parser.error(f"--t-end {args.t_end}: 0 < t_end <= {reference_end:g} (the reference's end)")
    # the event-driven runs first: the longest jobs
    with ProcessPoolExecutor(args.workers) as pool:
        ed_jobs = [(film, seed) for film in films for seed in reference_runs(film)[2]]
        md_jobs = [(film, index, args.t_end) for film in films for index in chosen[film]]
        ed = dict(zip(ed_jobs, pool.map(reference_run, ed_jobs)))
        md = dict(zip(md_jobs, pool.map(run_point, md_jobs)))
    results = {**study.provenance(__file__, argv), "t_end_t0": args.t_end, "films": {}}
    for film in films:
        n, dc, seeds, _ = reference_runs(film)
        base = point_scene(film, 0, args.t_end)
        curves = [curve(ed[(film, seed)]["path"], args.t_end * base.t0) for seed in seeds]
        times = curves[0][0]
        ed_t, ed_r = np.array([c[1] for c in curves]), np.array([c[2] for c in curves])
        t_init = base["system"]["temperature"]
        ref = reference(times, ed_t, ed_r, n, EARLY * base.t0, t_init)
        rows = []
        for index in chosen[film]:
            point = md[(film, index, args.t_end)]
            row = {key: point[key] for key in ("label", "force_law", "dt", "status", "wall_s_per_time") if key in point}
            if point["status"] == "ok":
                t = np.interp(times, point["time"], point["temperature"])  # the MD's times are its steps
                row.update({
                    "rms_dev_T": rms_dev(t, ref["T_ref"]),
                    "max_dev_T": float(np.max(np.abs(t / ref["T_ref"] - 1))),
                    "rms_dev_T_same_seed": rms_dev(t, ed_t[0]),
                    "t0_rel_error": fit_t0(times, t, t_init, EARLY * base.t0) / ref["t0_ed"] - 1,
                    "ruptures_per_particle_error": float((point["ruptures"][-1] - ref["ruptures_ref"]) / n),
                })
            rows.append(row)
        results["films"][film] = {
            "n": n, "rupture_distance": dc, "ed_seeds": len(seeds), "scene": base.to_dict(),
            "ed_wall_s_per_time": float(np.mean([ed[(film, s)]["wall_s_per_time"] for s in seeds])),
            "t0_theory": base.t0, "points": rows,
            **{key: value for key, value in ref.items() if not key.endswith("_ref")},
        }
    write(results, Path(args.out))


def write(results, out: Path):
    """report.json, report.md and work_precision.png in `out`."""
    figure, lines = draw(results)
    study.write_report(out, "report", results, lines, {"work_precision.png": figure})


ERRORS = [  # (key in a point, noise key, axis label)
    ("rms_dev_T", "noise_rms_dev_T", "rms of T_md / T_ED - 1"),
    ("t0_rel_error", "noise_t0_rel", "|t0 error| (relative)"),
    ("ruptures_per_particle_error", "noise_ruptures_per_particle", "|ruptures per particle error| at t_end"),
]


def draw(results):
    """The errors against cost per film (Pareto fronts) and the report's lines."""
    plt = study.pyplot()
    films = results["films"]
    fig, axes = plt.subplots(len(ERRORS), len(films), figsize=(6 * len(films), 4.5 * len(ERRORS)), squeeze=False)
    lines = ["# Work-precision of the MD", "",
             f"`{results['command']}`; commit {results['commit']}, wetmd {results['version']}.", "",
             ("Errors against the event-driven reference; each noise is the same statistic among the "
             "event-driven seeds (see run.py)."), ""]
    for column, (film, data) in enumerate(films.items()):
        ok = [p for p in data["points"] if p["status"] == "ok"]
        cost = np.array([p["wall_s_per_time"] for p in ok])
        for row, (key, noise_key, label) in enumerate(ERRORS):
            ax = axes[row][column]
            error = np.abs([p[key] for p in ok])
            # the realistic laws differ from the square well by their physics: off the front
            well = np.array([p["force_law"] in SQUARE_WELL_LAWS for p in ok])
            front = np.flatnonzero(well)[pareto(cost[well], error[well])]
            ax.loglog(cost[well], error[well], "o", label="the square well (well, shell laws)")
            ax.loglog(cost[~well], error[~well], "x", color="0.4", label="realistic laws (physics, not error)")
            ax.loglog(cost[front], error[front], "r-", label="Pareto front of the square well")
            for p, c, e in zip(ok, cost, error):
                ax.annotate(p["label"], (c, e), fontsize=6)
            ax.axhline(data[noise_key], color="0.5", ls="--", label="event-driven seed-to-seed noise")
            ax.set_xlabel("wall seconds per unit simulated time")
            ax.set_ylabel(label)
            ax.set_title(f"{film} film, N = {data['n']}, t < {results['t_end_t0']} t0")
            ax.legend(fontsize=7)
        lines += [f"## {film} film", "",
                  (f"Noise: rms dev T {data['noise_rms_dev_T']:.3g}, t0 {data['noise_t0_rel']:.3g}, "
                  f"ruptures per particle {data['noise_ruptures_per_particle']:.3g}. t0: event-driven "
                  f"{data['t0_ed']:.4g}, theory {data['t0_theory']:.4g}. Event-driven cost "
                  f"{data['ed_wall_s_per_time']:.3g} wall s per unit time."), "",
                  ("| point | status | wall s / time | rms dev T | max dev T | rms dev T (same seed) | t0 error | "
                  "ruptures/particle error |"), "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for p in data["points"]:
            if p["status"] == "ok":
                lines.append(f"| {p['label']} | ok | {p['wall_s_per_time']:.3g} | {p['rms_dev_T']:.3g} | "
                             f"{p['max_dev_T']:.3g} | {p['rms_dev_T_same_seed']:.3g} | {p['t0_rel_error']:+.3g} | "
                             f"{p['ruptures_per_particle_error']:+.3g} |")
            else:
                lines.append(f"| {p['label']} | {p['status']} | | | | | | |")
        lines.append("")
    fig.tight_layout()
    lines += ["![work-precision](work_precision.png)", "",
              "A measurement: each knob's cost beside its errors and the event-driven noise; no tolerance."]
    return fig, lines


if __name__ == "__main__":
    main()
