"""The MD's many-body limit: paired MD minus event-driven from shared states at 1.5 t0, against the core's stiffness and the step.

    python validation/many_body/run.py [--n 2000] [--seeds 6] [--rows default,k1,k4,k16,fine]
        [--replicas 4] [--replica-rows default,k16] [--wrap-end 8] [--workers 2]

For each seed the event-driven engine runs the paper's gas (phi = 1.95 %, thin film,
d_c = 1.07, walls in z) from t = 0 (to `--wrap-end` t0 where replicas are asked, else to
3 t0); its snapshot at 1.5 t0 (the clustered handoff) is the shared state. From it each
MD row (`ROWS`) continues to 3 t0, started at the state's temperature
(`wetmd.handoff.soft_sphere_state`): the default (the well law, the adaptive core at
t_c / 30), the core held at 1, 4 and 16 times the scene's stiffness (no adaptive
softening; t_c / 30 of that core), and the default at t_c / 60. Per row, at 3 t0, the
paired differences MD minus event-driven over the seeds, with Student-t 95 % intervals
on seeds - 1 degrees of freedom (`wetmd.paired`): T (relative), bridges per particle and
the mean coordination of the largest cluster (per particle).

The wrap-around (the largest cluster joining itself across the periodic box): every MD
run's time against its seed's event-driven run's, as the fraction of MD runs that wrap
first; for the `--replica-rows`, `--replicas` MD replicas per seed (replica 0 is the
row's own continuation, the others' velocities perturbed by 1 + 1e-9 xi at the handoff),
the other rows their own continuation only. With `--wrap-end` beyond 3 t0 the event-driven
runs and the replicas go on to it (the statistics are read at 3 t0 all the same).

Writes report.json (a list of rows, README.md says which keys) and report.md beside this
file; exits 1 unless the default row's and the convergence row's (`CONVERGED`: the
stiffest core) intervals each hold 0.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from wetmd import paired, study

HERE = Path(__file__).parent
START, END = 1.5, 3.0  # [t0]
SNAPSHOT_SPACING = 0.1  # [t0]: the wrap-around's resolution, and snapshots at START and END
STIFFNESS = 1.25e5
"""The scene's core stiffness [dE / d^2] (the scene's default): the fixed cores are multiples of it."""
ROWS = {
    "default": {"factor": None, "steps": 30, "md": {}},
    "k1": {"factor": 1, "steps": 30, "md": {"adaptive_stiffness": False}},
    "k4": {"factor": 4, "steps": 30, "md": {"adaptive_stiffness": False, "stiffness": 4 * STIFFNESS}},
    "k16": {"factor": 16, "steps": 30, "md": {"adaptive_stiffness": False, "stiffness": 16 * STIFFNESS}},
    "fine": {"factor": None, "steps": 60, "md": {}},
}
"""The MD rows: `factor` the core held at factor x the scene's stiffness (None: the adaptive
default), `steps` the steps per contact of the core in force, `md` the scene's md keys
(the step is set from `steps` where it is not the law's default of 30)."""
CONVERGED = "k16"
"""The row the MD must converge in: the stiffest core (its intervals hold 0)."""
STATISTICS = {"T_diff_3t0": ("temperature", True), "bridges_diff": ("bridges_per_particle", False),
              "coordination_diff": ("largest_cluster_coordination", False)}
"""report key -> (the snapshot statistic, relative difference?)."""


def scene_of(n: int, seed: int, t_end: float, row: str | None = None):
    """The study's scene to `t_end` [t0]; with `row`, that MD row's md keys and step."""
    from wetmd.md.model import MDModel

    snapshots = round(t_end / SNAPSHOT_SPACING) + 1
    scene = study.scene(system={"n_particles": n, "seed": seed, "boundaries": "walls-z"},
                        run={"t_end": t_end, "sample_interval": 0.025, "snapshots": snapshots})
    if row is None:
        return scene
    scene = scene.replace(md=ROWS[row]["md"])
    if ROWS[row]["steps"] != 30:
        scene = scene.replace(md={"dt": MDModel.of(scene).contact_time / ROWS[row]["steps"]})
    return scene


def event_driven(job):
    """One seed's event-driven run from t = 0 to `t_end` t0 (reused when complete)."""
    seed, n, t_end, folder = job
    path = Path(folder) / f"ed-n{n}-seed{seed}-to{t_end:g}t0.h5md"
    study.ensure(scene_of(n, seed, t_end), "ed", path, label="many_body")
    return seed, str(path)


def continuation(job):
    """One MD run of `row` from the event-driven state of `seed` at START to `t_end` t0
    (replica `k`, perturbed unless 0): its statistics at END (replica 0), wall s per
    simulated time [s / tau] and its wrap-around time [t0] (None: not by its end)."""
    from wetmd.analysis.snapshot import snapshot_statistics
    from wetmd.handoff import soft_sphere_state
    from wetmd.io.h5md import RunFile

    row, seed, k, n, t_end, source, folder = job
    with RunFile(source) as run:
        start = study.snapshot_near(run, START)
    scene = scene_of(n, seed, t_end, row)

    def matched():
        return study.replica_of(soft_sphere_state(start, scene)[0], seed, k)

    path = Path(folder) / f"md-{row}-n{n}-seed{seed}-to{t_end:g}t0-replica{k}.h5md"
    _, wall = study.ensure(scene, "md", path, matched, label=f"many_body: {row}, seed {seed}, replica {k}")
    with RunFile(path) as run:
        stats = snapshot_statistics(study.snapshot_near(run, END), scene) if k == 0 else None
        simulated = float(run.snapshot_times()[-1]) - start.time
    return row, seed, k, stats, wall / simulated, study.wrap_around_times(path)[0]


def censored(time, end: float):
    """A wrap-around time [t0] as a run that ends at `end` [t0] would see it (None: not by then)."""
    return time if time is not None and time <= end else None


def fmt(time) -> str:
    """A wrap-around time [t0] for the table ('none': not by the run's end)."""
    return f"{time:.2f}" if time is not None else "none"


def rows_of(results, reference, seeds, ends: dict, commit: str) -> list[dict]:
    """report.json's rows: per MD row the paired differences at END with their intervals,
    the fraction of its runs that wrap before their event-driven run (which counts as not
    wrapped where it wraps after the row's runs end, `ends[row]` [t0]), and the cost."""
    rows = []
    for name, spec in ROWS.items():
        mine = {(seed, k): r for row, seed, k, *r in results if row == name}
        if not mine:
            continue
        record = {"row": name, "core_stiffness_factor": spec["factor"], "steps_per_contact": spec["steps"],
                  "is_default": name == "default", "seeds": len(seeds)}
        for key, (stat, relative) in STATISTICS.items():
            differences = [mine[(s, 0)][0][stat] / reference[s]["stats"][stat] - 1.0 if relative
                           else mine[(s, 0)][0][stat] - reference[s]["stats"][stat] for s in seeds]
            check = paired.check(key, differences, 0.0)
            record[key], record[f"{key}_ci"] = check.mean, [check.low, check.high]
        wraps = {s: [mine[key][2] for key in sorted(mine) if key[0] == s] for s in seeds}
        record["replicas"] = len(wraps[seeds[0]])
        record["wrap_before_fraction"] = float(np.mean([
            study.fraction_before(wraps[s], censored(reference[s]["wrap"], ends[name])) for s in seeds]))
        record["md_wrap_t0"] = {str(s): wraps[s] for s in seeds}
        record["wall_s_per_time"] = float(np.mean([mine[(s, 0)][1] for s in seeds]))
        record["commit"] = commit
        rows.append(record)
    return rows


def failures(rows: list[dict]) -> list[str]:
    """The statistics of the default and the CONVERGED rows whose intervals do not hold 0."""
    failed = []
    for row in rows:
        if row["is_default"] or row["row"] == CONVERGED:
            for key in STATISTICS:
                low, high = row[f"{key}_ci"]
                if not low <= 0.0 <= high:
                    failed.append(f"{row['row']}: {key} {row[key]:+.3g} [{low:+.3g}, {high:+.3g}]")
    return failed


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--rows", default=",".join(ROWS), help=f"comma-separated, of {', '.join(ROWS)}")
    parser.add_argument("--replicas", type=int, default=4, help="MD replicas per seed for the wrap-around (0: none)")
    parser.add_argument("--replica-rows", default="default,k16", help="the rows given --replicas runs per seed")
    parser.add_argument("--wrap-end", type=float, default=8.0,
                        help="where the replicas and the event-driven runs end [t0], at least 3")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    rows = study.listed(parser, "--rows", args.rows, ROWS)
    replica_rows = [r for r in study.listed(parser, "--replica-rows", args.replica_rows, ROWS) if r in rows] \
        if args.replicas > 0 else []
    if args.wrap_end < END:
        parser.error(f"--wrap-end {args.wrap_end!r}: allowed is >= {END:g} (t0)")
    if CONVERGED not in rows or "default" not in rows:
        parser.error(f"--rows {args.rows!r}: the verdict needs the rows 'default' and {CONVERGED!r}")
    seeds = list(range(1, args.seeds + 1))
    ed_end = args.wrap_end if replica_rows else END
    folder = str(study.runs_folder("many_body"))
    with ProcessPoolExecutor(args.workers) as pool:
        sources = dict(pool.map(event_driven, [(s, args.n, ed_end, folder) for s in seeds]))
        jobs = [(row, s, k, args.n, ed_end if row in replica_rows else END, sources[s], folder)
                for row in rows for s in seeds for k in range(args.replicas if row in replica_rows else 1)]
        results = list(pool.map(continuation, sorted(jobs, key=job_cost, reverse=True)))
        reference = {s: {"stats": stats, "wrap": wrap} for s, stats, wrap in pool.map(
            reference_of, [(s, sources[s]) for s in seeds])}
    made = study.provenance(__file__, argv)
    report = rows_of(results, reference, seeds, {row: ed_end if row in replica_rows else END for row in rows},
                     made["commit"])
    lines = ["# The MD's many-body limit: MD minus event-driven at 3 t0 from shared states at 1.5 t0", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}. N = {args.n}, phi = 1.95 %, "
             f"thin film, d_c = 1.07, walls in z, {args.seeds} seeds; each cell the seed mean of the paired "
             f"difference [its Student-t {100 * paired.LEVEL:.0f} % interval]; T relative, the others per particle.",
             "", "| row | core stiffness / scene's | steps per contact | T | bridges per particle | "
                 "coordination (largest cluster) | MD runs per seed | MD runs wrapping before the event-driven run | "
                 "wall s per tau |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in report:
        cells = [f"{row[k]:+.4f} [{row[k + '_ci'][0]:+.4f}, {row[k + '_ci'][1]:+.4f}]" for k in STATISTICS]
        factor = row["core_stiffness_factor"] or "adaptive (default)"
        lines.append(f"| {row['row']} | {factor} | {row['steps_per_contact']} | " + " | ".join(cells)
                     + f" | {row['replicas']} | {row['wrap_before_fraction']:.2f} | {row['wall_s_per_time']:.3g} |")
    lines += ["", "Event-driven values at 3 t0 (seed means): " + ", ".join(
        f"{stat} {np.mean([reference[s]['stats'][stat] for s in seeds]):.4g}" for stat, _ in STATISTICS.values())]
    lines.append("Wrap-around [t0], event-driven / MD runs: " + "; ".join(
        f"seed {s} {fmt(reference[s]['wrap'])} / " + ", ".join(
            f"{row['row']} " + " ".join(fmt(t) for t in row["md_wrap_t0"][str(s)]) for row in report)
        for s in seeds) + f" (none: not by {ed_end:g} t0; ties count half)")
    line, status = study.verdict(failures(report), f" (the default's and the {CONVERGED} row's intervals hold 0)")
    lines += ["", line]
    study.write_report(HERE, "report", report, lines)
    return status


def reference_of(job):
    """(seed, the event-driven statistics at END, its wrap-around time [t0] or None)."""
    from wetmd.analysis.snapshot import snapshot_statistics
    from wetmd.io.h5md import RunFile

    seed, path = job
    with RunFile(path) as run:
        scene = run.scene
        stats = snapshot_statistics(study.snapshot_near(run, END), scene)
    return seed, stats, study.wrap_around_times(path)[0]


def job_cost(job) -> float:
    """A continuation's cost, roughly: the steps per simulated time of its row (the fixed
    cores' step shrinks as k^(-1/2); the adaptive core's is about the scene's at 32 times
    softer) times its length [t0]; the costliest run first keeps the workers busy."""
    spec = ROWS[job[0]]
    softening = 1.0 / 32.0 if spec["factor"] is None else spec["factor"]
    return spec["steps"] * softening**0.5 * (job[4] - START)


if __name__ == "__main__":
    raise SystemExit(main())
