"""Coordination numbers and the d_c scan, thin and thick film (event-driven; paper Figs. 17-19).

    python validation/dc_scan/run.py [--n 1000] [--t-end 1.25] [--values 1.01,1.035,1.07] [--workers 2]

Runs in the run cache (`wetmd.study.runs_folder`, study "dc_scan/FILM"), reused when
complete. Writes each film's scan tables to report-FILM/ and the runs' analysis to
report-FILM/analysis/; exits 1 unless every run's fitted t0 is within 2 % of
the theory's (`wetmd.study.SCAN_T0_TOLERANCE`).
"""

from __future__ import annotations

from pathlib import Path

from wetmd import study


def main(argv=None):
    args = study.scan_parser(__doc__, 1000, 1.25, "--values", "1.01,1.035,1.07").parse_args(argv)
    failed = []
    for film in ("thin", "thick"):
        scene = study.scene(system={"n_particles": args.n}, capillary={"film": film},
                            run={"t_end": args.t_end, **study.SCAN_RUN})
        failed += [f"{film} film, {name}" for name in study.scan_study(
            scene, "capillary.rupture_distance", args.values.split(","), f"dc_scan/{film}",
            Path(__file__).parent / f"report-{film}", workers=args.workers,
            **study.provenance(__file__, argv))]
    line, status = study.verdict(failed)
    print(line)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
