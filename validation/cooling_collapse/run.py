"""Cooling at three volume fractions (event-driven): the t/t0 collapse, the late law, the
energy partition and cluster growth (paper Figs. 3, 4, 5, 12).

    python validation/cooling_collapse/run.py [--n 1500] [--t-end 2.0] [--phi 0.0195,0.039,0.078] [--workers 2]

Runs in the run cache (`wetmd.study.runs_folder`, study "cooling_collapse"), reused when
complete. Writes the scan's tables and the runs' analysis to report/; exits 1 unless
every run's fitted t0 is within T0_TOLERANCE of the theory's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wetmd import study

T0_TOLERANCE = 0.02
"""Allowed |t0_fit / t0_theory - 1| (statistical error at these N: under 1 %)."""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1500)
    parser.add_argument("--t-end", type=float, default=2.0)
    parser.add_argument("--phi", default="0.0195,0.039,0.078")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    scene = study.scene(system={"n_particles": args.n}, run={"t_end": args.t_end, "sample_interval": 0.01,
                                                             "snapshots": 9})
    failed = study.scan_study(scene, "system.volume_fraction", args.phi.split(","), "cooling_collapse",
                              Path(__file__).parent / "report", T0_TOLERANCE, analysis=".", workers=args.workers,
                              **study.provenance(__file__, argv))
    line, status = study.verdict(failed)
    print(line)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
