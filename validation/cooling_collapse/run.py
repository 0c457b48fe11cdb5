"""Cooling at three volume fractions (event-driven): the t/t0 collapse, the late law, the
energy partition and cluster growth (paper Figs. 3, 4, 5, 12).

    python validation/cooling_collapse/run.py [--n 1500] [--t-end 2.0] [--runs DIR] [--workers 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wetmd.analysis.run import write_report
from wetmd.scan import scan, t0_within_tolerance
from wetmd.scene import Scene

T0_TOLERANCE = 0.02
"""Allowed |t0_fit / t0_theory - 1| (statistical error at these N: under 1 %)."""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1500)
    parser.add_argument("--t-end", type=float, default=2.0)
    parser.add_argument("--phi", default="0.0195,0.039,0.078")
    parser.add_argument("--runs", default="/tmp/wetmd-validation/phi")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    scene = Scene.from_dict({"system": {"n_particles": args.n},
                             "run": {"t_end": args.t_end, "sample_interval": 0.01, "snapshots": 9}})
    rows = scan(scene, "system.volume_fraction", args.phi.split(","), args.runs, engine="ed", workers=args.workers)
    write_report([r["file"] for r in rows if r["status"] != "failed"], Path(__file__).parent / "report", starts=50)
    return t0_within_tolerance(rows, T0_TOLERANCE, "phi")


if __name__ == "__main__":
    raise SystemExit(main())
