"""Coordination numbers and the d_c scan, thin and thick film (event-driven; paper Figs. 17-19).

    python validation/dc_scan/run.py [--n 1000] [--t-end 1.25] [--runs DIR] [--workers 2]
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from wetmd.analysis.run import write_report
from wetmd.scan import scan, t0_within_tolerance
from wetmd.scene import Scene

T0_TOLERANCE = 0.02
"""Allowed |t0_fit / t0_theory - 1| (statistical error at these N: under 1 %)."""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--t-end", type=float, default=1.25)
    parser.add_argument("--values", default="1.01,1.035,1.07")
    parser.add_argument("--runs", default="/tmp/wetmd-validation/dc")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    here = Path(__file__).parent
    status = 0
    for film in ("thin", "thick"):
        scene = Scene.from_dict({"system": {"n_particles": args.n}, "capillary": {"film": film},
                                 "run": {"t_end": args.t_end, "sample_interval": 0.01, "snapshots": 9}})
        runs = Path(args.runs) / film
        rows = scan(scene, "capillary.rupture_distance", args.values.split(","), runs, engine="ed",
                    workers=args.workers)
        target = here / f"report-{film}"
        target.mkdir(exist_ok=True)
        for name in ("scan.md", "scan.csv", "scan.png", "coordination_time.png"):
            shutil.copy(runs / name, target / name)
        write_report([r["file"] for r in rows if r["status"] != "failed"], target / "analysis", starts=50)
        status |= t0_within_tolerance(rows, T0_TOLERANCE, f"{film} film, d_c")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
