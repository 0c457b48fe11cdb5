"""The MD in the clustered regime: accuracy and cost from 1.5 t0 to 3 t0 against the event-driven model.

    python validation/clustered/run.py [--n 2000] [--seeds 3] [--workers 2]

For each seed, the event-driven engine runs the reference gas (phi = 1.95 %, thin film,
d_c = 1.07, periodic) from t = 0 to 1.5 t0; from that shared state the event-driven
engine and each MD variant (`VARIANTS`: today's default, the square-well law; the former
shell law with the adaptive stiffness, its shell inside and outside d_c; outside, at a
lower floor, with a doubled step and with half the shell width) continue to 3 t0, the MD
from the state as it is and, for the variants marked "T matched", from
`wetmd.handoff.soft_sphere_state` of it (the velocities scaled once so that the MD's
potential energy does not come out of the kinetic energy). Per variant, at 2, 2.5 and 3 t0:
T, bridges per particle, ruptures per particle since 1.5 t0, the mean cluster mass and
the mean coordination in the largest cluster, as the seed mean of MD / event-driven - 1
(paired: same state), with the standard error of those paired differences and, beside
it, the event-driven seed-to-seed spread of the statistic (relative standard deviation
over seeds / sqrt(seeds)); and the wall time of the continuation. Writes report.json,
report.md and clustered.png beside this file; exits 1 unless the chosen default
(`CHOSEN`) agrees with the event-driven engine (`checks`: paired Student-t intervals on
seeds - 1 degrees of freedom, each statistic at 3 t0 and T(t) over the continuation, none
wholly beyond TOLERANCE) and the MD is at least SPEEDUP_GOAL times faster there.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from wetmd import paired, study

HERE = Path(__file__).parent
START, END = 1.5, 3.0  # [t0]
CHECK_TIMES = (2.0, 2.5, 3.0)
SHELL = {"force_law": "shell"}
"""The former defaults' law, named: the scene's default law is now the square well."""
OUT, IN = {**SHELL, "thin_shell": "outside"}, {**SHELL, "thin_shell": "inside"}
ADAPTIVE, FIXED = {"adaptive_stiffness": True}, {"adaptive_stiffness": False}
MATCHED = {"match_temperature": True}
"""Not a scene key: the MD starts from `wetmd.handoff.soft_sphere_state` of the shared
state (velocities scaled once so that the MD's potential energy does not come out of the
kinetic energy), not from the state as it is."""
VARIANTS = {
    "event-driven": ("ed", {}),
    "today's default (the well law)": ("md", {}),
    "today's default, T matched": ("md", {**MATCHED}),
    "k fixed, shell inside (the defaults before)": ("md", {**FIXED, **IN}),
    "adaptive, shell inside": ("md", {**ADAPTIVE, **IN}),
    "adaptive, shell outside": ("md", {**ADAPTIVE, **OUT}),
    "adaptive, shell outside, floor dE / 4": ("md", {**ADAPTIVE, **OUT, "adaptive_floor": 0.25}),
    "adaptive, shell outside, dt = t_c / 15": ("md", {**ADAPTIVE, **OUT, "dt_fraction": 15}),
    "adaptive, shell outside, w = 0.01": ("md", {**ADAPTIVE, **OUT, "shell_width": 0.01}),
    "k fixed, shell outside, T matched": ("md", {**FIXED, **OUT, **MATCHED}),
    "adaptive, shell outside, T matched": ("md", {**ADAPTIVE, **OUT, **MATCHED}),
    "adaptive, shell outside, floor 4 dE, T matched": ("md", {**ADAPTIVE, **OUT, "adaptive_floor": 4.0, **MATCHED}),
    "adaptive, shell outside, floor dE / 4, T matched": ("md", {**ADAPTIVE, **OUT, "adaptive_floor": 0.25,
                                                               **MATCHED}),
    "adaptive, shell outside, dt = t_c / 15, T matched": ("md", {**ADAPTIVE, **OUT, "dt_fraction": 15, **MATCHED}),
    "adaptive, shell outside, w = 0.01, T matched": ("md", {**ADAPTIVE, **OUT, "shell_width": 0.01, **MATCHED}),
}
CHOSEN = "today's default, T matched"
STATISTICS = ("temperature", "bridges_per_particle", "ruptures_per_particle", "mean_cluster_mass",
              "largest_cluster_coordination")
TOLERANCE = 0.05
"""Allowed MD / event-driven - 1 at 3 t0 per statistic, and of T(t)'s mean over the
continuation (its largest excursion twice this): a verdict differs where a paired
interval lies wholly beyond it (`wetmd.paired`)."""
SPEEDUP_GOAL = 5.0


def scene_of(n: int, seed: int, t_end: float, md: dict):
    from wetmd.md.model import MDModel
    from wetmd.scene import Scene

    md = dict(md)
    md.pop("match_temperature", None)
    fraction = md.pop("dt_fraction", None)
    scene = Scene.from_dict({"system": {"n_particles": n, "seed": seed, "boundaries": "periodic"},
                             "run": {"t_end": t_end, "sample_interval": 0.025, "snapshots": 4}, "md": md})
    if fraction:
        scene = scene.replace(md={"dt": MDModel.of(scene).contact_time / fraction})
    return scene


def start_state(job):
    """The event-driven state of one seed at START t0 (its run file reused when complete)."""
    seed, n, folder = job
    scene = scene_of(n, seed, START, {}).replace(run={"snapshots": 2})
    path = Path(folder) / f"start-seed{seed}-ed.h5md"
    _, wall = study.ensure(scene, "ed", path, label="clustered")
    return seed, wall, str(path)


def statistics_of(state, scene, start) -> dict:
    """STATISTICS of `state`, its ruptures counted from `start` (the continuation's first state)."""
    from wetmd.analysis.snapshot import snapshot_statistics

    stats = snapshot_statistics(state, scene)
    stats["ruptures_per_particle"] = (state.ruptures - start.ruptures) / state.n_particles
    return {key: stats[key] for key in STATISTICS}


def continuation(job):
    """One variant's continuation of one seed from START to END t0; its statistics at
    CHECK_TIMES."""
    from wetmd.handoff import soft_sphere_state
    from wetmd.io.h5md import RunFile

    name, seed, n, start_path, folder = job
    engine, md = VARIANTS[name]
    scene = scene_of(n, seed, END, md)
    with RunFile(start_path) as run:
        start = run.snapshot(-1)
    slug = "-".join(f"{k}={v}" for k, v in md.items()) or "default"
    path = Path(folder) / f"{engine}-{slug}-seed{seed}.h5md"
    matched = (lambda: soft_sphere_state(start, scene)[0]) if md.get("match_temperature") else start
    _, wall = study.ensure(scene, engine, path, matched, label=f"clustered: {name}, seed {seed}")
    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        stats = {}
        for k in range(run.snapshot_count):
            state = run.snapshot(k)
            stats[round(state.time / scene.t0, 3)] = statistics_of(state, scene, start)
        return (name, seed, (t / scene.t0).tolist(), (temperature).tolist(), wall,
                {time: stats[min(stats, key=lambda s: abs(s - time))] for time in CHECK_TIMES})


def compare(results, seeds):
    """Per variant and check time: each statistic's paired relative difference (seed mean,
    its standard error) and the event-driven seed-to-seed spread."""
    by = {(name, seed): r for name, seed, *r in results}
    rows = []
    for name in VARIANTS:
        if name == "event-driven":
            continue
        row = {"variant": name, "wall_s": float(np.mean([by[(name, s)][2] for s in seeds])),
               "speedup": float(np.mean([by[("event-driven", s)][2] for s in seeds]) /
                                np.mean([by[(name, s)][2] for s in seeds]))}
        for time in CHECK_TIMES:
            for stat in STATISTICS:
                paired = study.paired_difference([by[(name, s)][3][time][stat] for s in seeds],
                                                 [by[("event-driven", s)][3][time][stat] for s in seeds])
                row[f"{stat}@{time}"] = {"md": paired["ours"], "ed": paired["reference"],
                                         "relative_difference": paired["difference"], "paired_sem": paired["paired_se"],
                                         "ed_spread": paired["reference_noise"]}
        row["checks"] = [c.to_dict() for c in checks(by, name, seeds)]
        rows.append(row)
    return rows


def checks(by: dict, name: str, seeds: list[int]) -> list:
    """The paired criteria of variant `name` against the event-driven runs (`by[(variant,
    seed)]`: times [t0], T, wall s, statistics per check time): each of STATISTICS at END t0,
    and T(t) over the continuation, the MD's samples at the event-driven ones' times."""
    out = [paired.check(f"{stat} at {END:g} t0", [by[(name, s)][3][END][stat] / by[("event-driven", s)][3][END][stat]
                                                  - 1.0 for s in seeds], TOLERANCE) for stat in STATISTICS]
    times = np.asarray(by[("event-driven", seeds[0])][0], dtype=float)
    ours = np.array([np.interp(times, by[(name, s)][0], by[(name, s)][1]) for s in seeds])
    theirs = np.array([np.interp(times, by[("event-driven", s)][0], by[("event-driven", s)][1]) for s in seeds])
    return out + paired.series_checks("T", ours, theirs, times, TOLERANCE, 2 * TOLERANCE)


def passes(row) -> list[str]:
    """The criteria of `row` that differ or give no verdict (one seed), and a missed speed goal."""
    failed = [c["name"] + ("" if c["ok"] is False else " (no verdict: one seed)") for c in row["checks"]
              if c["ok"] is not True]
    if row["speedup"] < SPEEDUP_GOAL:
        failed.append(f"speed-up {row['speedup']:.1f} < {SPEEDUP_GOAL}")
    return failed


FIGURE_T = ("event-driven", "k fixed, shell inside (the defaults before)", "adaptive, shell outside", CHOSEN)
"""The variants whose T(t) the figure shows: the handoff's transient and its removal."""
RESOLVED = ("temperature", "bridges_per_particle", "ruptures_per_particle", "largest_cluster_coordination")
"""The statistics of the work-precision panel: the mean cluster mass is left out there, its
event-driven seed spread (27 % at 3 t0) being larger than any variant's difference."""


def figure(results, rows, seeds):
    """T(t) of FIGURE_T from seed 1's shared state, and each variant's error against its cost."""
    from matplotlib.ticker import NullFormatter

    plt = study.pyplot()
    colours = plt.get_cmap("tab20").colors
    fig, (ax, front) = plt.subplots(1, 2, figsize=(12, 4.6))
    for k, name in enumerate(FIGURE_T):
        for name_, seed, t, temperature, *_ in results:
            if name_ == name and seed == seeds[0]:
                ax.plot(t, temperature, color=f"C{k}", lw=2.2 if name == "event-driven" else 1.2,
                        ls="-" if name == "event-driven" else "--", label=name)
    ax.set(xlabel="t / t0", ylabel="T [dE]", yscale="log", title=f"seed {seeds[0]}: T(t) from the shared state")
    ax.legend(fontsize=7)
    for k, row in enumerate(rows):
        error = max(abs(row[f"{stat}@{END}"]["relative_difference"]) for stat in RESOLVED)
        matched = VARIANTS[row["variant"]][1].get("match_temperature", False)
        front.scatter(row["wall_s"], error, color=colours[k % len(colours)], marker="s" if matched else "o", s=40,
                      label=row["variant"])
    front.axhline(TOLERANCE, color="gray", ls=":", label=f"tolerance {TOLERANCE}")
    front.set(xlabel="MD wall s per continuation (1.5 -> 3 t0)",
              ylabel="largest |MD / ED - 1| at 3 t0\n(T, bridges, ruptures, coordination)",
              xscale="log", yscale="log", title="work against error (squares: T matched at the handoff)")
    front.xaxis.set_minor_formatter(NullFormatter())
    front.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    runs = str(study.runs_folder("clustered"))
    seeds = list(range(1, args.seeds + 1))
    with ProcessPoolExecutor(args.workers) as pool:
        starts = {seed: (wall, path) for seed, wall, path in pool.map(start_state, [(s, args.n, runs)
                                                                                   for s in seeds])}
        jobs = [(name, seed, args.n, starts[seed][1], runs) for seed in seeds for name in VARIANTS]
        results = list(pool.map(continuation, jobs))
    rows = compare(results, seeds)
    made = study.provenance(__file__, argv)
    report = {**made, "scene": scene_of(args.n, 1, END, {}).to_dict(), "seeds": args.seeds,
              "start_t0": START, "end_t0": END, "tolerance": TOLERANCE, "speedup_goal": SPEEDUP_GOAL,
              "ed_wall_s_to_start": float(np.mean([w for w, _ in starts.values()])), "variants": rows}
    lines = ["# The MD past t0: continuations from shared event-driven states at 1.5 t0 to 3 t0", "",
             f"`{made['command']}`: N = {args.n}, phi = 1.95 %, thin film, d_c = 1.07, periodic, {args.seeds} seeds; "
             f"commit {made['commit']}, wetmd {made['version']}. Each cell: MD / event-driven - 1 (seed mean) +- paired standard error "
             "[event-driven seed spread].", ""]
    for time in CHECK_TIMES:
        lines += [f"At {time} t0:", "", "| variant | wall s | speed-up | " + " | ".join(STATISTICS) + " |",
                  "|" + " --- |" * (len(STATISTICS) + 3)]
        for row in rows:
            cells = [f"{row[f'{s}@{time}']['relative_difference']:+.3f} +- {row[f'{s}@{time}']['paired_sem']:.3f} "
                     f"[{row[f'{s}@{time}']['ed_spread']:.3f}]" for s in STATISTICS]
            lines.append(f"| {row['variant']} | {row['wall_s']:.0f} | {row['speedup']:.1f} | " + " | ".join(cells) + " |")
        lines.append("")
    lines.append("Event-driven values (seed means): " + "; ".join(
        f"{time} t0: " + ", ".join(f"{s} {rows[0][f'{s}@{time}']['ed']:.4g}" for s in STATISTICS)
        for time in CHECK_TIMES))
    chosen = next(r for r in rows if r["variant"] == CHOSEN)
    line, status = study.verdict(passes(chosen), f" by the chosen default ({CHOSEN})")
    lines += ["", f"Checks (the chosen default): paired Student-t {100 * paired.LEVEL:.0f} % intervals over the seeds, "
                  f"every statistic at {END:g} t0 and T(t)'s mean over the continuation within {TOLERANCE}, its "
                  f"largest excursion within {2 * TOLERANCE} (a criterion differs where its interval lies wholly "
                  f"beyond), speed-up >= {SPEEDUP_GOAL}: "
                  + "; ".join(paired.PairedCheck.from_dict(c).line() for c in chosen["checks"]) + f". {line}"]
    study.write_report(HERE, "report", report, lines, {"clustered.png": figure(results, rows, seeds)})
    return status


if __name__ == "__main__":
    raise SystemExit(main())
