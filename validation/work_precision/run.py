"""Work-precision of the MD: run time against error, measured against the event-driven reference.

    python validation/work_precision/run.py [--n 500] [--t-end 1.5] [--ed-seeds 3] [--films thin,thick]

For each film model: event-driven runs for `--ed-seeds` seeds give the reference curve and
its seed-to-seed noise; MD runs from seed 1's initial state sweep the accuracy knobs
(core stiffness k with dt = t_c / 30, the dt fraction at the default k, the shell width,
the force law, float32). Per point: wall time per unit simulated time, and the errors
against the event-driven mean — max |T_md/T_ed - 1| over t < t_end, t0 fitted, ruptures
per particle — each beside the seed-to-seed noise of the reference. Writes report.json,
report.md and work_precision.png (error against cost, Pareto front marked).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from wetmd.analysis.cooling import fit_t0
from wetmd.ed import EventDrivenEngine
from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.scene import Scene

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


def curve(engine, times):
    temps, ruptures = [], []
    for t in times:
        engine.advance_to(t)
        temps.append(engine.state().temperature())
        ruptures.append(engine.observables()["rupture_count"])
    return np.array(temps), np.array(ruptures, dtype=float)


def pareto(cost, error):
    order = np.argsort(cost)
    front, best = [], np.inf
    for i in order:
        if error[i] < best:
            front.append(int(i))
            best = error[i]
    return front


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500)
    parser.add_argument("--t-end", type=float, default=1.5, help="in t0")
    parser.add_argument("--ed-seeds", type=int, default=3)
    parser.add_argument("--films", default="thin,thick")
    args = parser.parse_args(argv)
    results = {"command": " ".join(sys.argv), "films": {}}
    for film in args.films.split(","):
        base = Scene.from_dict({"system": {"n_particles": args.n}, "capillary": {"film": film}})
        times = np.linspace(0, args.t_end, 61)[1:] * base.t0
        ed_t, ed_r = [], []
        for seed in range(1, args.ed_seeds + 1):
            scene = base.replace(system={"seed": seed})
            t, r = curve(EventDrivenEngine(scene, initial_state(scene)), times)
            ed_t.append(t)
            ed_r.append(r)
        ed_t, ed_r = np.array(ed_t), np.array(ed_r)
        mean_t, mean_r = ed_t.mean(axis=0), ed_r.mean(axis=0)
        noise_t = float(np.max(ed_t.std(axis=0, ddof=1) / mean_t))
        noise_r = float(np.std(ed_r[:, -1], ddof=1) / args.n)
        t0_ed = fit_t0(times, mean_t, 45.0, 0.5 * base.t0)
        state = initial_state(base)
        rows = []
        for label, md, fraction in POINTS:
            scene = base.replace(md=md)
            scene = scene.replace(md={"dt": scene.contact_time / fraction})
            engine = MDEngine(scene, state)
            try:
                t, r = curve(engine, times)
                status = "ok"
            except RuntimeError as err:
                t, r, status = None, None, f"failed: {err}"
            row = {"label": label, "dt": scene.dt, "status": status,
                   "wall_s_per_time": engine.wall_time / max(engine.time, 1e-12)}
            if t is not None:
                row.update({
                    "max_rel_dev_T": float(np.max(np.abs(t / ed_t[0] - 1))),
                    "max_rel_dev_T_vs_mean": float(np.max(np.abs(t / mean_t - 1))),
                    "t0_rel_error": fit_t0(times, t, 45.0, 0.5 * base.t0) / t0_ed - 1,
                    "ruptures_per_particle_error": float((r[-1] - ed_r[0][-1]) / args.n),
                })
            rows.append(row)
            print(json.dumps(row), flush=True)
        results["films"][film] = {"noise_rel_T": noise_t, "noise_ruptures_per_particle": noise_r, "t0_ed": t0_ed,
                                  "t0_theory": base.t0, "points": rows}
    (HERE / "report.json").write_text(json.dumps(results, indent=1) + "\n")
    draw(results)


def draw(results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    films = results["films"]
    fig, axes = plt.subplots(1, len(films), figsize=(6 * len(films), 4.5), squeeze=False)
    lines = ["# Work-precision of the MD", "", f"Command: `{results['command']}`", ""]
    for ax, (film, data) in zip(axes[0], films.items()):
        ok = [p for p in data["points"] if p["status"] == "ok"]
        cost = np.array([p["wall_s_per_time"] for p in ok])
        error = np.array([p["max_rel_dev_T"] for p in ok])
        front = pareto(cost, error)
        ax.loglog(cost, error, "o")
        ax.loglog(cost[front], error[front], "r-", label="Pareto front")
        for p, c, e in zip(ok, cost, error):
            ax.annotate(p["label"], (c, e), fontsize=6)
        ax.axhline(data["noise_rel_T"], color="0.5", ls="--", label="seed-to-seed noise of T")
        ax.set_xlabel("wall seconds per unit simulated time")
        ax.set_ylabel("max |T_md / T_ed - 1|")
        ax.set_title(f"{film} film")
        ax.legend(fontsize=7)
        lines += [f"## {film} film (noise of T: {data['noise_rel_T']:.3g}; of ruptures per particle: "
                  f"{data['noise_ruptures_per_particle']:.3g})", "",
                  "| point | status | wall s / time | max dev T (same seed) | dev T vs ED mean | t0 error | "
                  "ruptures/particle error |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for p in data["points"]:
            if p["status"] == "ok":
                lines.append(f"| {p['label']} | ok | {p['wall_s_per_time']:.3g} | {p['max_rel_dev_T']:.3g} | "
                             f"{p['max_rel_dev_T_vs_mean']:.3g} | {p['t0_rel_error']:+.3g} | "
                             f"{p['ruptures_per_particle_error']:+.3g} |")
            else:
                lines.append(f"| {p['label']} | {p['status']} | {p['wall_s_per_time']:.3g} | | | | |")
        lines.append("")
    fig.tight_layout()
    fig.savefig(HERE / "work_precision.png", dpi=110)
    lines += ["![work-precision](work_precision.png)", ""]
    (HERE / "report.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
