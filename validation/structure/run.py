"""Structure formation past t0: percolation, fractal aggregates, the size-distribution
collapse, the growth law and the largest cluster's two regimes (paper Figs. 4, 5, 8-19).

    python validation/structure/run.py [--n 32768] [--seeds 3] [--phi 0.0195,0.039]
        [--films thin,thick] [--boxes walls-z,periodic] [--extra N:PHI:FILM:SEEDS,...]
        [--dc-values 1.01,1.035,1.07] [--dc-n 4096] [--dc-seeds 3] [--dc-t-end 6] [--dc-late-end 20]
        [--engine-pairs N:SEEDS] [--workers 2] [--out DIR]

Each (box, phi, film, seed) is one MD run from t = 0 to T_END t0 (past the paper's
percolation time), a snapshot every 0.1 t0, in the paper's box (walls in z, periodic in x
and y) and, beside it, the periodic box (`--boxes`); a run with no percolating cluster by
then is continued to LATE_END t0 (structure_runs.py). `wetmd.analysis.analyze_run` reads
each run; per (box, N, phi, film) the seeds are combined (mean, 95 % interval) and checked
against the paper (structure_checks.py). `--extra` adds configurations in every box (e.g.
4096:0.0195:thin:3, 32768:0.156:thin:3): a second N, to show what is finite size, or
15.6 %, where the paper's Fig. 13 shows the largest cluster's D = 3 regime. The
coordination against d_c (Figs. 17-19) is a `wetmd scan` of capillary.rupture_distance on
Dask for each film in the first box (`--dc-values`, N = `--dc-n`, `--dc-seeds` seeds, to
`--dc-t-end` t0, runs whose T is still above 0.06 dE continued to `--dc-late-end` t0;
`--dc-values ''` skips it). The event-driven cross-check continues the reference gas of
validation/clustered/reference_gas.py from the run cache, where it was made; `--engine-pairs
N:SEEDS` adds, in the first box, the event-driven run from each MD seed's initial state.

Every run lies in the run cache (`wetmd.study.runs_folder`, study "structure"): reused when
complete, resumed when killed. Writes report.json (a list of rows, one per (box, N, phi,
film): the compared keys, the commit, and the entry's whole record), report.md and
structure.png beside this file (or in `--out`), with the d_c scan dc_coordination.png and
dc_coordination.json (`structure_checks.dc_coordination`'s records); exits 1 when a check fails at the study's N (`--n`) in the
first box. The other rows' verdicts are reported beside them and do not set the exit status.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from structure_checks import (
    cross_check,
    dc_coordination,
    dc_table,
    engine_pairs,
    entry,
    markdown,
    report_row,
)
from structure_figures import dc_figure, figure
from structure_runs import (
    BOXES,
    T_END,
    dc_scan,
    extend_reference,
    reference_paths,
    run_one,
    scene_of,
)

from wetmd import study

HERE = Path(__file__).parent


def configurations(args, parser) -> dict:
    """(box, N, phi, film) -> seeds, from --n, --seeds, --phi, --films, --boxes and --extra."""
    boxes = args.boxes.split(",")
    phis = [float(p) for p in args.phi.split(",")]
    if [b for b in boxes if b not in BOXES] or [p for p in phis if p not in T_END]:
        parser.error(f"--boxes {args.boxes} / --phi {args.phi}: boxes among {BOXES}, phi among {sorted(T_END)}")
    if args.n < 2 or args.seeds < 1:
        parser.error(f"--n {args.n} / --seeds {args.seeds}: at least 2 particles and 1 seed")
    seeds_of = {(box, args.n, phi, film): args.seeds for box in boxes for phi in phis for film in args.films.split(",")}
    for item in filter(None, args.extra.split(",")):
        try:
            n, phi, film, seeds = item.split(":")
            n, phi, seeds = int(n), float(phi), int(seeds)
        except ValueError:
            parser.error(f"--extra {item!r}: expected N:PHI:FILM:SEEDS, e.g. 32768:0.0195:thin:1")
        if phi not in T_END or film not in ("thin", "thick") or n < 2 or seeds < 1:
            parser.error(f"--extra {item!r}: phi must be one of {sorted(T_END)}, film thin or thick, "
                         "N at least 2, seeds at least 1")
        for box in boxes:
            seeds_of[(box, n, phi, film)] = seeds  # an --extra of a configuration above sets its seeds
    return seeds_of


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=32768)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--phi", default="0.0195,0.039")
    parser.add_argument("--films", default="thin,thick")
    parser.add_argument("--boxes", default=",".join(BOXES), help="the first sets the exit status")
    parser.add_argument("--extra", default="",
                        help="more configurations, N:PHI:FILM:SEEDS,... (one given above: its number of seeds)")
    parser.add_argument("--dc-values", default="1.01,1.035,1.07")
    parser.add_argument("--dc-n", type=int, default=4096)
    parser.add_argument("--dc-seeds", type=int, default=3)
    parser.add_argument("--dc-t-end", type=float, default=6.0)
    parser.add_argument("--dc-late-end", type=float, default=20.0,
                        help="[t0] continue the scan runs whose T stays above 0.06 dE to here")
    parser.add_argument("--engine-pairs", default="", metavar="N:SEEDS",
                        help="also run the event-driven engine from the MD's initial states at phi = 1.95 %%, "
                             "thin film, N particles, seeds 1..SEEDS (hours each past t0)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=str(HERE), help="folder of the report (default: this folder)")
    args = parser.parse_args(argv)
    seeds_of = configurations(args, parser)
    first = args.boxes.split(",")[0]
    pair_jobs = []
    if args.engine_pairs:
        try:
            n, seeds = (int(v) for v in args.engine_pairs.split(":"))
        except ValueError:
            parser.error(f"--engine-pairs {args.engine_pairs!r}: expected N:SEEDS, e.g. 2000:1")
        if n < 2 or seeds < 1:
            parser.error(f"--engine-pairs {args.engine_pairs!r}: N at least 2, seeds at least 1")
        pair_jobs = [(n, 0.0195, "thin", seed, first) for seed in range(1, seeds + 1)]
    jobs = [(n, phi, film, seed, box) for (box, n, phi, film), count in seeds_of.items()
            for seed in range(1, count + 1)]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        # the event-driven continuation first: the longest job
        reference = [pool.submit(extend_reference, engine) for engine in ("ed", "md")
                     if reference_paths(engine)[0].exists()]
        event_driven = [pool.submit(run_one, job, "ed") for job in pair_jobs]
        md_of_pairs = [pool.submit(run_one, job) for job in pair_jobs]
        results = list(pool.map(run_one, jobs))
        pairs = [(md.result()[1], ed.result()[1]) for md, ed in zip(md_of_pairs, event_driven)]
        for job in reference:
            job.result()
    summaries = {key: [s for (n, phi, film, _, box), s in results if (box, n, phi, film) == key] for key in seeds_of}
    entries = [entry(key, summaries[key]) for key in seeds_of]
    dc_rows = dc_scan(args.dc_values.split(","), args.dc_n, args.dc_seeds, args.dc_t_end, args.dc_late_end, first,
                      args.workers) if args.dc_values else {}
    made = study.provenance(__file__, argv)
    for e in entries:
        e.update(made, scene=scene_of(e["n_particles"], e["volume_fraction"], e["film"], 1, e["boundaries"]).to_dict())
    lines = markdown(entries, made, time.perf_counter() - start)
    failed, beside = [], []
    for e in entries:
        for name, verdict in e["verdicts"].items():
            if verdict == "FAIL":
                (failed if e["n_particles"] == args.n and e["boundaries"] == first else beside).append(
                    f"{e['boundaries']}/{e['volume_fraction']}/{e['film']}/{e['n_particles']}: {name}")
    lines += cross_check(entries)
    lines += engine_pairs(pairs, first)
    dc_records = dc_coordination(dc_rows)
    if dc_records:
        dc_lines, dc_failed = dc_table(dc_records, args.dc_n, args.dc_t_end, args.dc_late_end, first)
        lines += dc_lines
        failed += dc_failed
    if beside:
        lines.append(f"Outside the tolerance in the other rows (finite size, or the periodic box; they do not set "
                     f"the exit status): {', '.join(beside)}.")
    line, status = study.verdict(failed, f" at N = {args.n} in the {first} box")
    lines.append(line)
    rows = [{**report_row(e, made["commit"]), "entry": e} for e in entries]
    figures = {"structure.png": figure(entries, summaries)}
    if dc_records:
        figures["dc_coordination.png"] = dc_figure(dc_records)
    study.write_report(args.out, "report", rows, lines, figures)
    if dc_records:  # beside the report, in the folder write_report made
        (Path(args.out) / "dc_coordination.json").write_text(json.dumps(
            {"n_particles": args.dc_n, "volume_fraction": 0.0195, "boundaries": first, "t_end_over_t0": args.dc_t_end,
             "continued_to_over_t0": args.dc_late_end, "commit": made["commit"], "rows": dc_records}, indent=1) + "\n")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
