"""Do the paper's walls set an earlier percolation time? The study's gas with walls in z.

    python validation/structure/boundaries.py [--n 4096] [--seeds 5] [--workers 2]
        [--runs /tmp/wetmd-validation/structure]

The paper's boxes have elastic walls in z (periodic in x and y); the study's are periodic.
Here the study's MD runs (`run.py`'s `run_one`: 1.95 %, thin film, to 5 t0, continued to
8 t0 while no cluster wraps around the box) are made at N = `--n` for seeds 1..`--seeds`
in both boxes (the periodic runs are the study's, reused). Per box, the seed mean [95 %
interval] of the wrap-around time (around x or y with walls), of the reach-across time
(spheres across x or y) and, with walls, of the time a cluster first touches both walls.

Writes boundaries.md and boundaries.json beside this file; a diagnosis: it checks no
tolerance.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import run as study  # noqa: E402  (the study's run_one, scene and seed statistics)

PHI, FILM = 0.0195, "thin"
BOXES = ("periodic", "walls-z")


def walls_joined(path: Path) -> float | None:
    """The first snapshot time [t0] of `path` (or of its continuation to LATE_END) with a
    cluster whose spheres touch both walls; None if none by the end."""
    from wetmd.analysis.clusters import Clusters
    from wetmd.io.h5md import RunFile

    late = path.with_name(f"{path.stem}-to{study.LATE_END[PHI]:g}t0{path.suffix}")
    for part in [path] + ([late] if late.exists() else []):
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
    mean, interval = study.combine(have) if have else (None, [None, None])
    return {"per_seed": values, "mean": mean, "interval": interval, "not_by_end": len(values) - len(have)}


def fmt(entry: dict) -> str:
    if entry["mean"] is None:
        return "none"
    text = f"{entry['mean']:.2f} [{entry['interval'][0]:.2f}, {entry['interval'][1]:.2f}] (" + ", ".join(
        "none" if v is None else f"{v:.1f}" for v in entry["per_seed"]) + ")"
    return text + (f", {entry['not_by_end']} not by the end" if entry["not_by_end"] else "")


def main(argv=None):
    from wetmd import __version__
    from wetmd.provenance import source_commit, write_report

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4096)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", default="/tmp/wetmd-validation/structure")
    args = parser.parse_args(argv)
    Path(args.runs).mkdir(parents=True, exist_ok=True)
    jobs = [(args.n, PHI, FILM, seed, args.runs) for seed in range(1, args.seeds + 1)]
    with ProcessPoolExecutor(args.workers) as pool:
        done = {box: list(pool.map(partial(study.run_one, boundaries=box), jobs)) for box in BOXES}
    rows = {}
    for box in BOXES:
        summaries = [summary for _, summary in done[box]]
        t0 = summaries[0]["t0_theory"]
        times = {key: [s[key] / t0 if s[key] is not None else None for s in summaries]
                 for key in ("percolation_time", "reach_across_time")}
        rows[box] = {"wrap_around_t0": seed_mean(times["percolation_time"]),
                     "reach_across_t0": seed_mean(times["reach_across_time"]),
                     "wall_s_per_run": float(np.mean([s["wall_s"] for s in summaries]))}
        if box != "periodic":
            tag = f"-{box}"
            paths = [Path(args.runs) / f"md-n{args.n}-phi{PHI}-{FILM}{tag}-seed{seed}.h5md"
                     for seed in range(1, args.seeds + 1)]
            rows[box]["joins_walls_t0"] = seed_mean([walls_joined(p) for p in paths])
    commit = source_commit(HERE)
    scene = study.scene_of(args.n, PHI, FILM, 1, boundaries="walls-z").to_dict()
    report = {"command": "python validation/structure/boundaries.py " + " ".join(argv or []), "commit": commit,
              "version": __version__, "n_particles": args.n, "volume_fraction": PHI, "film": FILM,
              "seeds": args.seeds, "scene_with_walls": scene, "boxes": rows}
    lines = [f"# Percolation with walls in z against the periodic box (N = {args.n}, phi = 1.95 %, thin film)", "",
             f"Commit {commit}, wetmd {__version__}; {args.seeds} seeds per box, the study's MD settings, a snapshot "
             "every 0.1 t0. Seed mean [95 % interval] (per seed), in t0.", "",
             "| box | wrap-around | reach-across | touches both walls | wall s per run |",
             "| --- | --- | --- | --- | --- |"]
    for box, row in rows.items():
        joins = fmt(row["joins_walls_t0"]) if "joins_walls_t0" in row else "-"
        lines.append(f"| {box} | {fmt(row['wrap_around_t0'])} | {fmt(row['reach_across_t0'])} | {joins} "
                     f"| {row['wall_s_per_run']:.0f} |")
    write_report(HERE, "boundaries", report, lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
