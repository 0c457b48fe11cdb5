"""Do the paper's walls set an earlier percolation time? The study's gas with walls in z.

    python validation/structure/boundaries.py [--configs 4096:5,32768:3] [--workers 2]

The paper's boxes have elastic walls in z (periodic in x and y). Here the study's MD runs
(structure_runs.py's `run_one`: 1.95 %, thin film, to 5 t0, continued to 8 t0 while no
cluster wraps around the box; made or reused in the run cache, the same files run.py
reads) are made for each N:SEEDS of `--configs`, seeds 1..SEEDS, in both boxes. Per N and box,
the seed mean [95 % interval] of the wrap-around time (around x or y with walls), of the
reach-across time (spheres across x or y) and, with walls, of the time a cluster first
touches both walls, and the share of the particles in the layers within 2 d of a wall at
the end of the runs to 5 t0 (4 / L of them at t = 0).

Each row's wrap-around mean is held to the paper's t_c (about 4 t0, Fig. 10, walls in z,
N = 1 048 576) with run.py's tolerance of 1 t0. Writes boundaries.md and boundaries.json
beside this file; exits 1 when the box with walls at the largest N misses it (the
periodic rows and the smaller N are reported and do not set the exit status).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from structure_checks import check_of, within
from structure_runs import BOXES, run_one, run_path, scene_of, with_continuation

from wetmd import study

HERE = Path(__file__).parent
PHI, FILM = 0.0195, "thin"
CHECK = "percolation_time_over_t0"
PAPER_WRAP, TOLERANCE, _ = check_of(CHECK, PHI)
"""[t0]: the paper's percolation time at 1.95 % and run.py's tolerance on the seed mean."""


WALL_LAYER = 2.0
"""[d]: the layers next to each wall whose share of the particles is reported."""


def near_walls(path: Path) -> float:
    """The share of the particles within WALL_LAYER of a wall at the last snapshot of `path`."""
    from wetmd.io.h5md import RunFile

    with RunFile(path) as run:
        z, length = run.snapshot(-1).positions[:, 2], run.box().length
    return float(np.mean((z < WALL_LAYER) | (z > length - WALL_LAYER)))


def walls_joined(path: Path) -> float | None:
    """The first snapshot time [t0] of `path` (a run at PHI, or its continuation to LATE_END) with a
    cluster whose spheres touch both walls; None if none by the end."""
    from wetmd.analysis.clusters import Clusters
    from wetmd.io.h5md import RunFile

    for part in with_continuation(path, PHI):
        with RunFile(part) as run:
            scene, box = run.scene, run.box()
            times = run.snapshot_times() / scene.t0
            for index, t in enumerate(times):
                if Clusters(box, scene.rupture_energy).compute(run.snapshot(index)).joins_walls.any():
                    return float(t)
    return None


def seed_mean(values: list) -> dict:
    """Mean and 95 % interval over seeds (None: not by the end, left out and counted)."""
    have = [v for v in values if v is not None]
    mean, interval = study.seed_interval(have) if have else (None, [None, None])
    return {"per_seed": values, "mean": mean, "interval": interval, "not_by_end": len(values) - len(have)}


def fmt(entry: dict) -> str:
    if entry["mean"] is None:
        return "none"
    text = f"{entry['mean']:.2f} [{entry['interval'][0]:.2f}, {entry['interval'][1]:.2f}] (" + ", ".join(
        "none" if v is None else f"{v:.1f}" for v in entry["per_seed"]) + ")"
    return text + (f", {entry['not_by_end']} not by the end" if entry["not_by_end"] else "")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", default="4096:5,32768:3", help="N:SEEDS,... (seeds 1..SEEDS of each N)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    configs = [tuple(int(v) for v in item.split(":")) for item in args.configs.split(",")]
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for n, seeds in configs:
            for box in BOXES:
                jobs = [(n, PHI, FILM, seed, box) for seed in range(1, seeds + 1)]
                summaries = [summary for _, summary in pool.map(run_one, jobs)]
                t0 = summaries[0]["t0_theory"]
                times = {key: [s[key] / t0 if s[key] is not None else None for s in summaries]
                         for key in ("percolation_time", "reach_across_time")}
                paths = [run_path("md", *job) for job in jobs]
                row = {"n_particles": n, "box": box, "seeds": seeds,
                       "wrap_around_t0": seed_mean(times["percolation_time"]),
                       "reach_across_t0": seed_mean(times["reach_across_time"]),
                       "near_walls_at_5t0": float(np.mean([near_walls(p) for p in paths])),
                       "wall_s_per_run": float(np.mean([s["wall_s"] for s in summaries]))}
                if box != "periodic":
                    row["joins_walls_t0"] = seed_mean([walls_joined(p) for p in paths])
                wrap = row["wrap_around_t0"]
                row["passes"] = bool(wrap["mean"] is not None and not wrap["not_by_end"]
                                     and within(CHECK, wrap["mean"], check_of(CHECK, PHI)))
                rows.append(row)
    largest = max(n for n, _ in configs)
    decisive = next(row for row in rows if row["n_particles"] == largest and row["box"] == "walls-z")
    made = study.provenance(__file__, argv)
    scene = scene_of(configs[0][0], PHI, FILM, 1, boundaries="walls-z").to_dict()
    report = {**made, "volume_fraction": PHI, "film": FILM, "wall_layer_d": WALL_LAYER,
              "scene_with_walls": scene, "paper_wrap_around_t0": PAPER_WRAP, "tolerance_t0": TOLERANCE,
              "checked": {"n_particles": largest, "box": "walls-z", "passes": decisive["passes"]}, "rows": rows}
    lines = ["# Percolation with walls in z against the periodic box (phi = 1.95 %, thin film)", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}; the study's MD settings, a snapshot every 0.1 t0. Seed mean "
             f"[95 % interval] (per seed), in t0; 'near the walls': the particles within {WALL_LAYER:g} d of "
             "either wall (of z = 0 or L in the periodic box) at 5 t0, mean over the seeds. Paper: "
             f"{PAPER_WRAP:g} t0 (walls in z); tolerance {TOLERANCE:g} t0 on the wrap-around mean, every seed "
             f"wrapped; checked: walls at N = {largest} (the other rows reported).", "",
             "| N | box | seeds | wrap-around | reach-across | touches both walls | near the walls at 5 t0 "
             "| wall s per run | wrap-around within the tolerance |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        joins = fmt(row["joins_walls_t0"]) if "joins_walls_t0" in row else "-"
        lines.append(f"| {row['n_particles']} | {row['box']} | {row['seeds']} | {fmt(row['wrap_around_t0'])} "
                     f"| {fmt(row['reach_across_t0'])} | {joins} | {row['near_walls_at_5t0']:.3f} "
                     f"| {row['wall_s_per_run']:.0f} | {'pass' if row['passes'] else 'FAIL'}"
                     f"{' (checked)' if row is decisive else ''} |")
    study.write_report(HERE, "boundaries", report, lines)
    return 0 if decisive["passes"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
