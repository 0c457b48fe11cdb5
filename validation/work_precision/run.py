"""Work-precision of the MD: run time against error, measured against the event-driven reference.

    python validation/work_precision/run.py [--n 2000] [--t-end 2.0] [--ed-seeds 4]
        [--films thin,thick] [--thin-points all] [--thick-points 0,1,2,6,7] [--out DIR]
    python validation/work_precision/run.py --merge DIR/report.json DIR2/report.json

For each film model, event-driven runs of seeds 1..K give the reference; MD runs from seed
1's initial state sweep the accuracy knobs (core stiffness k with dt = t_c / 30, the dt
fraction at the default k, the shell width, the force law, float32, the skin). Per point:
wall time per unit simulated time, and three errors, each beside the noise of the same
statistic among the event-driven runs:

* rms of T_md / T_ref - 1 over the sample times, T_ref the mean of the event-driven seeds
  2..K. Its noise floor is the same statistic for each event-driven seed against the mean
  of the other K - 1 seeds (rms over seeds): a faithful MD sits on the floor.
* t0 fitted to T_md against t0 fitted to the mean event-driven curve (noise: the spread of
  t0 among the seeds).
* ruptures per particle at t_end against the mean of seeds 2..K (noise: their spread).

Writes report.json, report.md and work_precision.png (errors against cost, Pareto fronts)
to --out (default: this folder); --merge joins the film sections of several report.json
files (one film per process, run side by side) into this folder's report.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from wetmd import study
from wetmd.analysis.cooling import fit_t0
from wetmd.ed import EventDrivenEngine
from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.md.model import MDModel

HERE = Path(__file__).parent
POINTS = [  # (label, md keys, dt fraction)
    ("k=1.25e5, dt=t_c/30 (default)", {}, 30),
    ("k=1.25e5, dt=t_c/15", {}, 15),
    ("k=1.25e5, dt=t_c/60", {}, 60),
    ("k=1.25e4, dt=t_c/30", {"stiffness": 1.25e4}, 30),
    ("k=3e3, dt=t_c/30", {"stiffness": 3e3, "max_overlap": 0.3}, 30),
    ("k=1.25e6, dt=t_c/30", {"stiffness": 1.25e6}, 30),
    ("w=0.01", {"shell_width": 0.01}, 30),
    ("w=0.035", {"shell_width": 0.035}, 30),
    ("constant law", {"force_law": "constant"}, 30),
    ("willett law", {"force_law": "willett"}, 30),
    ("float32", {"precision": "float32"}, 30),
    ("skin 0.6", {"skin": 0.6}, 30),
]
EARLY = 0.5  # t0 is fitted on t <= EARLY * t0 (theory)


def curve(engine, times):
    """T and the rupture count at each time [energy, count]."""
    temps, ruptures = [], []
    for t in times:
        engine.advance_to(t)
        temps.append(engine.state().temperature())
        ruptures.append(engine.observables()["rupture_count"])
    return np.array(temps), np.array(ruptures, dtype=float)


def rms_dev(temps, reference):
    """rms over the sample times of temps / reference - 1."""
    return float(np.sqrt(np.mean((temps / reference - 1.0) ** 2)))


def reference(times, ed_t, ed_r, n, t_fit):
    """The event-driven reference: curves, noise floors of each error (seed 1 is the MD's)."""
    k = len(ed_t)
    if k < 3:
        raise SystemExit(f"--ed-seeds = {k}: the noise floor needs at least 3 event-driven seeds")
    others = [np.delete(ed_t, i, axis=0).mean(axis=0) for i in range(k)]
    t0s = [fit_t0(times, t, 45.0, t_fit) for t in ed_t]
    return {
        "T_ref": ed_t[1:].mean(axis=0),
        "ruptures_ref": float(ed_r[1:, -1].mean()),
        "t0_ed": fit_t0(times, ed_t.mean(axis=0), 45.0, t_fit),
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
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--t-end", type=float, default=2.0, help="in t0")
    parser.add_argument("--ed-seeds", type=int, default=4)
    parser.add_argument("--films", default="thin,thick")
    parser.add_argument("--thin-points", default="all", help="indices into POINTS run for the thin film")
    parser.add_argument("--thick-points", default="0,1,2,6,7", help="indices into POINTS run for the thick film")
    parser.add_argument("--out", default=str(HERE), help="folder of the report")
    parser.add_argument("--merge", nargs="+", metavar="REPORT_JSON", help="join these reports' films instead")
    args = parser.parse_args(argv)
    if args.merge:
        parts = [json.loads(Path(path).read_text()) for path in args.merge]
        merged = {**parts[0], **study.provenance(__file__, argv),
                  "parts": [part["command"] for part in parts],
                  "films": {film: data for part in parts for film, data in part["films"].items()}}
        return write(merged, Path(args.out))
    results = {**study.provenance(__file__, argv), "n": args.n, "t_end_t0": args.t_end, "films": {}}
    for film in args.films.split(","):
        # the core stiffness fixed and the thin film's shell inside d_c, as this study was made (the
        # adaptive stiffness and the shell outside, the defaults since: validation/md_defaults)
        base = study.scene(system={"n_particles": args.n}, capillary={"film": film},
                           md={"adaptive_stiffness": False, "thin_shell": "inside"})
        times = np.linspace(0, args.t_end, 81)[1:] * base.t0
        t_fit = EARLY * base.t0
        ed_t, ed_r, ed_wall = [], [], []
        for seed in range(1, args.ed_seeds + 1):
            scene = base.replace(system={"seed": seed})
            engine = EventDrivenEngine(scene, initial_state(scene))
            t, r = curve(engine, times)
            ed_t.append(t)
            ed_r.append(r)
            ed_wall.append(engine.wall_time / engine.time)
            print(f"{film} ED seed {seed}: {engine.wall_time:.0f} s", flush=True)
        ed_t, ed_r = np.array(ed_t), np.array(ed_r)
        ref = reference(times, ed_t, ed_r, args.n, t_fit)
        state = initial_state(base)
        points = args.thin_points if film == "thin" else args.thick_points
        chosen = range(len(POINTS)) if points == "all" else [int(i) for i in points.split(",")]
        rows = []
        for index in chosen:
            label, md, fraction = POINTS[index]
            scene = base.replace(md=md)
            scene = scene.replace(md={"dt": MDModel.of(scene).contact_time / fraction})
            engine = MDEngine(scene, state)
            try:
                t, r = curve(engine, times)
                status = "ok"
            except RuntimeError as err:
                t, r, status = None, None, f"failed: {err}"
            row = {"label": label, "dt": MDModel.of(scene).dt, "status": status,
                   "wall_s_per_time": engine.wall_time / max(engine.time, 1e-12)}
            if t is not None:
                row.update({
                    "rms_dev_T": rms_dev(t, ref["T_ref"]),
                    "max_dev_T": float(np.max(np.abs(t / ref["T_ref"] - 1))),
                    "rms_dev_T_same_seed": rms_dev(t, ed_t[0]),
                    "t0_rel_error": fit_t0(times, t, 45.0, t_fit) / ref["t0_ed"] - 1,
                    "ruptures_per_particle_error": float((r[-1] - ref["ruptures_ref"]) / args.n),
                })
            rows.append(row)
            print(json.dumps(row), flush=True)
        results["films"][film] = {
            "scene": base.to_dict(), "ed_wall_s_per_time": float(np.mean(ed_wall)), "t0_theory": base.t0,
            "points": rows,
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
            front = pareto(cost, error)
            ax.loglog(cost, error, "o")
            ax.loglog(cost[front], error[front], "r-", label="Pareto front")
            for p, c, e in zip(ok, cost, error):
                ax.annotate(p["label"], (c, e), fontsize=6)
            ax.axhline(data[noise_key], color="0.5", ls="--", label="event-driven seed-to-seed noise")
            ax.set_xlabel("wall seconds per unit simulated time")
            ax.set_ylabel(label)
            ax.set_title(f"{film} film, N = {results['n']}, t < {results['t_end_t0']} t0")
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
                lines.append(f"| {p['label']} | {p['status']} | {p['wall_s_per_time']:.3g} | | | | | |")
        lines.append("")
    fig.tight_layout()
    lines += ["![work-precision](work_precision.png)", "",
              "A measurement: each knob's cost beside its errors and the event-driven noise; no tolerance."]
    return fig, lines


if __name__ == "__main__":
    main()
