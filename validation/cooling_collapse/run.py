"""Cooling at three volume fractions (event-driven): the t/t0 collapse, the late law, the
energy partition and cluster growth (paper Figs. 3, 4, 5, 12).

    python validation/cooling_collapse/run.py [--n 1500] [--t-end 2.0] [--phi 0.0195,0.039,0.078] [--workers 2]

Runs in the run cache (`wetmd.study.runs_folder`, study "cooling_collapse"), reused when
complete. Writes the scan's tables and the runs' analysis to report/; exits 1 unless
every run's fitted t0 is within 2 % of the theory's
(`wetmd.study.SCAN_T0_TOLERANCE`).
"""

from __future__ import annotations

from pathlib import Path

from wetmd import study


def main(argv=None):
    args = study.scan_parser(__doc__, 1500, 2.0, "--phi", "0.0195,0.039,0.078").parse_args(argv)
    scene = study.scene(system={"n_particles": args.n}, run={"t_end": args.t_end, **study.SCAN_RUN})
    failed = study.scan_study(scene, "system.volume_fraction", args.phi.split(","), "cooling_collapse",
                              Path(__file__).parent / "report", analysis=".", workers=args.workers,
                              **study.provenance(__file__, argv))
    line, status = study.verdict(failed)
    print(line)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
