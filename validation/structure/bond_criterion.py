"""Does the bond criterion set the late wrap-around? The percolation times with and without it.

    python validation/structure/bond_criterion.py [--n 32768] [--film thin] [--seeds 5] [--box walls-z]

Reads the runs `run.py` made (it runs nothing; structure_runs.py finds them in the run
cache): the MD's seeds at phi = 1.95 % and their
continuations to 8 t0. For each seed, the first snapshot from FROM t0 on with a cluster
that wraps around the box, and the first with one that reaches across it, taking as bonds
(a) the bridged pairs whose relative kinetic energy is below dE (the paper's criterion,
the study's) and (b) every bridged pair. If the paper had counted every bridge, (b) would
be its percolation time.

Writes bond_criterion.md and bond_criterion.json beside this file; a diagnosis: it
checks no tolerance.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from structure_runs import BOXES, run_path, with_continuation

from wetmd import study

HERE = Path(__file__).parent

PHI = 0.0195
FROM = 2.0  # [t0]: no run of the study percolates earlier at 1.95 %
CRITERIA = {"bound": None, "every bridge": math.inf}
"""Bond criterion -> the rupture energy `Clusters` cuts the relative kinetic energy at
(None: the scene's dE)."""


def first_times(paths: list[Path]) -> dict:
    """{criterion: (wrap-around, reach-across) times [t0], None where not by the end}."""
    from wetmd.analysis.clusters import Clusters
    from wetmd.io.h5md import RunFile

    found = {name: [None, None] for name in CRITERIA}
    for path in paths:
        with RunFile(path) as run:
            scene, box = run.scene, run.box()
            times = run.snapshot_times() / scene.t0
            for index in np.flatnonzero(times >= FROM):
                state = None
                for name, cut in CRITERIA.items():
                    if None not in found[name]:
                        continue
                    if state is None:
                        state = run.snapshot(int(index))
                    clusters = Clusters(box, scene.rupture_energy if cut is None else cut).compute(state)
                    for k, event in enumerate((clusters.percolating.any(), clusters.reaches_across.any())):
                        if event and found[name][k] is None:
                            found[name][k] = float(times[index])
    return found


def fmt(value) -> str:
    return "none" if value is None else f"{value:.1f}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--box", default=BOXES[0], choices=BOXES)
    parser.add_argument("--n", type=int, default=32768)
    parser.add_argument("--film", default="thin", choices=("thin", "thick"))
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args(argv)
    rows = []
    for seed in range(1, args.seeds + 1):
        path = run_path("md", args.n, PHI, args.film, seed, args.box)
        if not path.exists():
            raise SystemExit(f"bond_criterion.py: no run {path} (run run.py first)")
        paths = with_continuation(path, PHI)
        rows.append({"seed": seed, "runs": [p.name for p in paths], **first_times(paths)})
    made = study.provenance(__file__, argv)
    report = {**made, "boundaries": args.box, "n_particles": args.n, "film": args.film,
              "volume_fraction": PHI, "from_t0": FROM, "seeds": rows}
    names = list(CRITERIA)
    lines = [f"# Percolation times by bond criterion (N = {args.n}, phi = 1.95 %, {args.film} film, {args.box})", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}. First snapshot (about every 0.1 t0) with a cluster that "
             "wraps around "
             "the box / reaches across it, in t0; 'bound': bridged pairs with relative kinetic energy below dE "
             "(the study's), 'every bridge': no cut.", "",
             "| seed | " + " | ".join(f"{name}: wrap-around / reach-across" for name in names) + " |",
             "| --- | " + " | ".join("---" for _ in names) + " |"]
    for row in rows:
        lines.append(f"| {row['seed']} | " + " | ".join(f"{fmt(row[name][0])} / {fmt(row[name][1])}"
                                                       for name in names) + " |")
    for name in names:
        wraps = [row[name][0] for row in rows]
        mean = float(np.mean(wraps)) if None not in wraps else None
        shown = (f"{mean:.2f} t0" if mean is not None
                 else f"none ({wraps.count(None)} of {len(rows)} seeds not wrapped by the end)")
        lines.append(f"\n{name}: mean wrap-around {shown} over {len(rows)} seeds")
    study.write_report(HERE, "bond_criterion", report, lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
