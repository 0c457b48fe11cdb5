"""Coordination numbers and the d_c scan, thin and thick film (event-driven; paper Figs. 17-19).

    python validation/dc_scan/run.py [--n 1000] [--t-end 1.25] [--values 1.01,1.035,1.07] [--workers 2]

Runs in the run cache (`wetmd.study.runs_folder`, study "dc_scan/FILM"), reused when
complete. Writes each film's scan tables to report-FILM/ and the runs' analysis to
report-FILM/analysis/; exits 1 unless every run's fitted t0 is within T0_TOLERANCE of
the theory's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wetmd import study

T0_TOLERANCE = 0.02
"""Allowed |t0_fit / t0_theory - 1| (statistical error at these N: under 1 %)."""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--t-end", type=float, default=1.25)
    parser.add_argument("--values", default="1.01,1.035,1.07")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    failed = []
    for film in ("thin", "thick"):
        scene = study.scene(system={"n_particles": args.n}, capillary={"film": film},
                            run={"t_end": args.t_end, "sample_interval": 0.01, "snapshots": 9})
        failed += [f"{film} film, {name}" for name in study.scan_study(
            scene, "capillary.rupture_distance", args.values.split(","), f"dc_scan/{film}",
            Path(__file__).parent / f"report-{film}", T0_TOLERANCE, workers=args.workers,
            **study.provenance(__file__, argv))]
    line, status = study.verdict(failed)
    print(line)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
