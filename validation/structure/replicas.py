"""Is the late wrap-around the MD's? MD replicas from the event-driven engine pairs' states at 1.5 t0.

    python validation/structure/replicas.py [--seeds 3] [--replicas 8] [--ed-replicas 0]
        [--fixed-core-replicas 0] [--costly-seeds 1,2] [--box walls-z] [--workers 2]

The engine pairs of `run.py --engine-pairs 2000:3` (N = 2000, phi = 1.95 %, thin film, both
engines from the same initial state to 5 t0, in the run cache, `--box` theirs) scatter too much seed to seed to order the
engines. Here the structure is shared instead: from each event-driven run's snapshot at
START t0 the MD (the study's settings) continues to the same end in `--replicas` replicas,
each started at the state's temperature (`wetmd.handoff.soft_sphere_state`) with the
velocities multiplied by 1 + 1e-9 xi (xi standard normal, replica 0 unperturbed): after a
few collision times they are independent trajectories from one state. The event-driven
run's own continuation of that state is one more sample of the same question, and
`--ed-replicas K` adds K event-driven replicas of it (perturbed alike, about 40 minutes
each), and `--fixed-core-replicas K` K MD replicas with the core at the scene's stiffness
throughout (no adaptive softening: the fewest extra bonds, at four times the cost). If the MD
wrapped around the box later than the event-driven model, the event-driven wrap-around
time would sit low in the distribution of the MD replicas' times, seed after seed.
Writes replicas.md and replicas.json beside this file; reports, checks no tolerance.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np
from structure_runs import BOXES, run_path

from wetmd import study

START = 1.5  # [t0]
KINDS = {"ed": {}, "md": {}, "md-fixed": {"adaptive_stiffness": False}}
"""Replica kinds: the md keys each sets over the study's scene. "md-fixed": the MD with
its core at the scene's stiffness throughout (validation/clustered: the fewest extra bonds)."""
N = 2000


def event_driven_path(seed: int, box: str):
    """The engine pair's event-driven run of `seed` in `box`."""
    return run_path("ed", N, 0.0195, "thin", seed, box)


def replica(job, box: str):
    """One replica of `engine` from the event-driven state at START: (engine, seed, replica,
    wrap-around and reach-across times [t0] or None, wall s). The MD starts at the state's
    temperature, the event-driven engine from the state as it is; replica 0 unperturbed."""
    from wetmd.handoff import soft_sphere_state
    from wetmd.io.h5md import RunFile

    kind, seed, k = job
    engine = "ed" if kind == "ed" else "md"
    source = event_driven_path(seed, box)
    with RunFile(source) as run:
        scene = run.scene
        start = study.snapshot_near(run, START)
    spacing = 0.1
    scene = scene.replace(run={"snapshots": round((scene["run"]["t_end"] - START) / spacing) + 1},
                          md=KINDS[kind])

    def perturbed():
        return study.replica_of(soft_sphere_state(start, scene)[0] if engine == "md" else start.copy(), seed, k)

    path = source.parent / "replicas" / f"{kind}-n{N}-{box}-seed{seed}-from{START:g}t0-replica{k}.h5md"
    path.parent.mkdir(parents=True, exist_ok=True)
    _, wall = study.ensure(scene, engine, path, perturbed, label="replicas")
    times = study.wrap_around_times(path)
    print(f"replicas: {kind}, seed {seed}, replica {k}: wrap-around {times[0]}, reach-across {times[1]} "
          f"({wall:.0f} s)", flush=True)
    return kind, seed, k, *times, wall


def fmt(value) -> str:
    return f"{value:.1f}" if value is not None else "none"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--replicas", type=int, default=8)
    parser.add_argument("--ed-replicas", type=int, default=0)
    parser.add_argument("--box", default=BOXES[0], choices=BOXES, help="the engine pairs' box")
    parser.add_argument("--fixed-core-replicas", type=int, default=0)
    parser.add_argument("--costly-seeds", default="",
                        help="comma-separated seeds given the event-driven and fixed-core replicas (default: all)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    seeds = list(range(1, args.seeds + 1))
    costly = [int(s) for s in args.costly_seeds.split(",") if s] or seeds
    jobs = [("ed", seed, k) for seed in costly for k in range(1, args.ed_replicas + 1)]
    jobs += [("md", seed, k) for seed in seeds for k in range(args.replicas)]
    jobs += [("md-fixed", seed, k) for seed in costly for k in range(args.fixed_core_replicas)]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(partial(replica, box=args.box), jobs))
        reference = dict(zip(seeds, pool.map(study.wrap_around_times,
                                             [event_driven_path(s, args.box) for s in seeds])))
    rows = []
    for seed in seeds:
        mine = [r for r in results if r[0] == "md" and r[1] == seed]
        wrap = [r[3] for r in mine]
        ed_wrap = [reference[seed][0]] + [r[3] for r in results if r[0] == "ed" and r[1] == seed]
        rows.append({"seed": seed, "event_driven_wrap_t0": ed_wrap, "event_driven_reach_t0": reference[seed][1],
                     "md_wrap_t0": wrap, "md_reach_t0": [r[4] for r in mine],
                     "md_wrapped_by_end": int(sum(w is not None for w in wrap)),
                     "fraction_of_md_wrapping_before_event_driven": [study.fraction_before(wrap, x) for x in ed_wrap],
                     "md_wall_s": float(np.mean([r[5] for r in mine])),
                     "md_fixed_core_wrap_t0": [r[3] for r in results if r[0] == "md-fixed" and r[1] == seed]})
    from wetmd.io.h5md import RunFile

    with RunFile(event_driven_path(seeds[0], args.box)) as run:
        end = run.scene["run"]["t_end"]
        scene = run.scene.to_dict()
    made = study.provenance(__file__, argv)
    report = {**made, "scene": scene, "start_t0": START, "end_t0": end,
              "perturbation": study.REPLICA_PERTURBATION, "seeds": rows}
    lines = [f"# MD replicas from the event-driven states at {START} t0 (N = {N}, 1.95 %, thin film, {args.box})", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}; {args.replicas} MD replicas per seed to {end} t0, "
             f"T matched, velocities perturbed by {study.REPLICA_PERTURBATION:g} (replica 0: none); for seeds "
             f"{', '.join(map(str, costly))}: {args.ed_replicas} event-driven replica(s) beside the event-driven "
             f"run itself, {args.fixed_core_replicas} fixed-core MD replica(s).", "",
             "| seed | event-driven wrap-around [t0] (the run; its replicas) / the run's reach-across | "
             "MD replicas' wrap-around [t0] | "
             f"MD wrapped by {end} t0 | MD replicas wrapping before the event-driven run | "
             "MD reach-across [t0] | MD replicas with the fixed core: wrap-around [t0] |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        lines.append(f"| {row['seed']} | " + ", ".join(fmt(w) for w in row["event_driven_wrap_t0"])
                     + f" / {fmt(row['event_driven_reach_t0'])} | " + ", ".join(fmt(w) for w in row["md_wrap_t0"])
                     + f" | {row['md_wrapped_by_end']} of {args.replicas} | "
                     + ", ".join(f"{x:.2f}" for x in row["fraction_of_md_wrapping_before_event_driven"]) + " | "
                     + ", ".join(fmt(w) for w in row["md_reach_t0"]) + " | "
                     + (", ".join(fmt(w) for w in row["md_fixed_core_wrap_t0"]) or "-") + " |")
    study.write_report(Path(__file__).parent, "replicas", report, lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
