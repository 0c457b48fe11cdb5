"""Where does T_rot exceed T_tr? The energy partition by cluster mass, in both engines.

    python validation/structure/rotation.py [--seeds 3] [--large-seeds 3] [--large-n 4096,32768:2]
        [--boxes walls-z,periodic] [--out FOLDER]

Reads the runs `run.py` made in each box of `--boxes` (it runs nothing; structure_runs.py
finds them in the run cache): the engine pairs (N = 2000, phi = 1.95 %, thin film, both
engines from one initial state, `run.py --engine-pairs 2000:3`) and the MD's thin-film
seeds at each `--large-n`; a group whose runs are missing is skipped and named. At TIMES (the
nearest snapshot; a time past a run's last snapshot is left out of its group, so a run still
being made, or stopped early, is read up to where it is) each run's clusters, percolating
ones included (the paper's partition of all 3N degrees of freedom), are split by mass into
CLASSES; per class, pooled over the seeds
(energies and degrees of freedom summed, as `wetmd.analysis.partition` defines the
temperatures), the number of clusters, T_tr and T_rot of that class alone, and for the
whole gas T_rot / T_tr and T_int / T_tr. Also, for the largest class, how its rotational
energy compares with what incoherent internal motion alone would put into rotation
(T_rot = T_int of that class: velocities at random about the centre of mass share their
energy evenly among all 3 m - 3 degrees of freedom). Two more readings of the whole gas's
T_rot / T_tr: near-straight clusters counted straight (NEARLY_STRAIGHT), and every bridged
pair a bond (the bond criterion's part in it).

Writes rotation.md and rotation.json beside this file (or in `--out`); a diagnosis: it checks
no tolerance.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np
from structure_runs import BOXES, run_path

from wetmd import study

HERE = Path(__file__).parent
TIMES = (1.0, 1.5, 2.0, 2.5, 3.0)  # [t0]
CLASSES = ((1, 1), (2, 2), (3, 9), (10, None))
"""Cluster masses [particles], inclusive; None: no upper bound."""
NEARLY_STRAIGHT = 0.05
"""A second reading: clusters count as straight up to this smallest-to-largest principal
moment (the analysis takes 1e-8), to see whether near-straight clusters set T_rot."""


def class_label(low: int, high: int | None) -> str:
    return f"{low}" if high == low else f"{low}+" if high is None else f"{low}-{high}"


def snapshot_energies(path: Path, times) -> dict:
    """{t/t0: (the run's `ClusterEnergies` at the nearest snapshot, the same with clusters
    counted straight up to NEARLY_STRAIGHT, the same with every bridged pair a bond (no cut
    on the relative kinetic energy), the snapshot's t/t0)} for each of `times` [t0] within half
    a snapshot interval of the run's span."""
    from wetmd.analysis.clusters import Clusters
    from wetmd.analysis.partition import cluster_energies
    from wetmd.io.h5md import RunFile

    out = {}
    with RunFile(path) as run:
        scene, box = run.scene, run.box()
        when = run.snapshot_times() / scene.t0
        reach = when[-1] + (np.diff(when).max() / 2 if len(when) > 1 else 0.0)
        for t in (t for t in times if t <= reach):
            index = int(np.argmin(np.abs(when - t)))
            state = run.snapshot(index)
            clusters = Clusters(box, scene.rupture_energy).compute(state)
            every_bridge = Clusters(box, math.inf).compute(state)
            out[t] = (cluster_energies(clusters), cluster_energies(clusters, NEARLY_STRAIGHT),
                      cluster_energies(every_bridge), float(when[index]))
    return out


def pooled(energies: list):
    """One `ClusterEnergies` of the clusters of several snapshots (seeds): the rows joined."""
    from wetmd.analysis.partition import ClusterEnergies

    return ClusterEnergies(*(np.concatenate([getattr(e, field.name) for e in energies])
                             for field in dataclasses.fields(ClusterEnergies)))


def over_T_tr(temperature: float, partition) -> float | None:
    """`temperature` [energy] over the partition's T_tr; None where no cluster translates."""
    return temperature / partition.T_tr if partition.T_tr else None


def summarise(energies) -> dict:
    """The whole gas's ratios and each mass class's count, T_tr and T_rot [energy]."""
    whole = energies.partition()
    row = {"T_tr": whole.T_tr, "T_rot_over_T_tr": over_T_tr(whole.T_rot, whole),
           "T_int_over_T_tr": over_T_tr(whole.T_int, whole), "classes": {}}
    for low, high in CLASSES:
        select = (energies.masses >= low) & (energies.masses <= (high if high is not None else np.inf))
        part = energies.partition(select)
        row["classes"][class_label(low, high)] = {
            "clusters": int(select.sum()), "T_tr": part.T_tr, "T_rot": part.T_rot, "T_int": part.T_int,
            "rotation_share": part.E_rot / whole.E_rot if whole.E_rot else None,
        }
    return row


def fmt(value, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="engine-pair seeds (N = 2000; 0: none)")
    parser.add_argument("--large-n", default="32768",
                        help="the MD's N, comma-separated, each N or N:SEEDS (e.g. 4096,32768:2)")
    parser.add_argument("--large-seeds", type=int, default=3, help="MD seeds at an N of --large-n that names none")
    parser.add_argument("--boxes", default=",".join(BOXES))
    parser.add_argument("--out", type=Path, default=HERE, help="folder of rotation.md and rotation.json")
    args = parser.parse_args(argv)
    try:
        large = {int(item.split(":")[0]): int(item.split(":")[1]) if ":" in item else args.large_seeds
                 for item in args.large_n.split(",")}
    except ValueError:
        parser.error(f"--large-n {args.large_n!r}: comma-separated N or N:SEEDS, e.g. 4096,32768:2")
    pairs = {("ed", 2000): args.seeds, ("md", 2000): args.seeds} if args.seeds else {}
    seeds = {**pairs, **{("md", n): count for n, count in large.items()}}
    groups = {(box, engine, n): [run_path(engine, n, 0.0195, "thin", s, box) for s in range(1, count + 1)]
              for box in args.boxes.split(",") for (engine, n), count in seeds.items()}
    missing = [key for key, paths in groups.items() if not all(p.exists() for p in paths)]
    groups = {key: paths for key, paths in groups.items() if key not in missing}
    rows = []
    for (box, engine, n), paths in groups.items():
        per_run = [snapshot_energies(path, TIMES) for path in paths]
        for t in (t for t in TIMES if all(t in run for run in per_run)):
            row = summarise(pooled([run[t][0] for run in per_run]))
            straight = pooled([run[t][1] for run in per_run]).partition()
            bridged = pooled([run[t][2] for run in per_run]).partition()
            row.update(boundaries=box, engine=engine, n_particles=n, seeds=len(paths), t_over_t0=t,
                       snapshot_t_over_t0=[run[t][3] for run in per_run],
                       T_rot_over_T_tr_nearly_straight=over_T_tr(straight.T_rot, straight),
                       T_rot_over_T_tr_every_bridge=over_T_tr(bridged.T_rot, bridged))
            rows.append(row)
    made = study.provenance(__file__, argv)
    largest = class_label(*CLASSES[-1])
    report = {**made, "runs": {"-".join(map(str, key)): [p.name for p in paths] for key, paths in groups.items()},
              "missing": ["-".join(map(str, key)) for key in missing],
              "classes": [class_label(*c) for c in CLASSES], "rows": rows}
    names = [class_label(*c) for c in CLASSES[1:]]
    lines = ["# The energy partition by cluster mass (phi = 1.95 %, thin film)", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}. Seeds pooled (energies and "
             "degrees of freedom summed); every cluster, percolating ones included. Temperatures in dE; 'share': the class's part of all rotational "
             f"energy; 'T_rot / T_int ({largest})': its rotation against what incoherent internal motion "
             f"alone would give (1); 'nearly straight': T_rot / T_tr with clusters counted straight up to a "
             f"smallest principal moment of {NEARLY_STRAIGHT:g} of the largest (the analysis: 1e-8); 'every "
             "bridge': T_rot / T_tr with every bridged pair a bond (the analysis: those with relative kinetic "
             "energy below dE).", "",
             "| box | engine | N | seeds | t / t0 | T_tr | T_rot / T_tr (nearly straight; every bridge) | T_int / T_tr "
             "| clusters "
             + " / ".join(names) + " | T_rot " + " / ".join(names)
             + f" | T_tr ({largest}) | T_rot / T_tr ({largest}) | share ({largest}) "
             f"| T_rot / T_int ({largest}) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        classes = row["classes"]
        big = classes[largest]
        lines.append(
            f"| {row['boundaries']} | {row['engine']} | {row['n_particles']} | {row['seeds']} | {row['t_over_t0']:g} | {fmt(row['T_tr'])} "
            f"| {fmt(row['T_rot_over_T_tr'])} ({fmt(row['T_rot_over_T_tr_nearly_straight'])}; "
            f"{fmt(row['T_rot_over_T_tr_every_bridge'])}) "
            f"| {fmt(row['T_int_over_T_tr'])} | "
            + " / ".join(str(classes[c]["clusters"]) for c in names) + " | "
            + " / ".join(fmt(classes[c]["T_rot"]) if classes[c]["clusters"] else "-" for c in names)
            + f" | {fmt(big['T_tr'])} | {fmt(big['T_rot'] / big['T_tr'] if big['clusters'] and big['T_tr'] else None)} "
            f"| {fmt(big['rotation_share'])} | "
            f"{fmt(big['T_rot'] / big['T_int'] if big['clusters'] and big['T_int'] else None, 1)} |")
    if missing:
        lines += ["", "Not run yet (skipped): " + ", ".join(" ".join(map(str, key)) for key in missing) + "."]
    study.write_report(args.out, "rotation", report, lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
