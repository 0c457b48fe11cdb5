"""The `wetmd` command line.

    wetmd run [SCENE.toml] [--engine md|ed] [--out FILE.h5] [--set key=value ...]
              [--initial FILE.h5 [--initial-snapshot K]] [--force] [--quiet] [--debug]
    wetmd run --resume FILE.h5
    wetmd analyze RUN.h5 [RUN.h5 ...] [--out DIR] [--starts K]
    wetmd compare [SCENE.toml] [--seeds K] [--out DIR]
    wetmd scan [SCENE.toml] --param KEY --values V1,V2,... [--engine md|ed] [--scheduler ADDRESS] [--out DIR]
    wetmd bench [--sizes N1,N2] [--variants V1,V2] [--rupture-error] [--ed-sizes N1,N2]
                [--lammps-sizes N1,N2] [--device cuda] [--out DIR]
    wetmd export RUN.h5 --xyz FILE.xyz

Errors in the input end with a one-line message and exit status 2 (no traceback
unless ``--debug``); a run stopped as untrustworthy exits with status 3.
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path

from .bench import VARIANTS
from .runner import ENGINES
from .scene import DIAMETER, Scene


def default_scene() -> Scene:
    """The embedded default scene (`wetmd/default_scene.toml`)."""
    return Scene.from_toml(resources.files("wetmd").joinpath("default_scene.toml").read_text())


def load_scene(path: str | None, overrides: list[str]) -> Scene:
    scene = Scene.load(path) if path else default_scene()
    return scene.with_overrides(overrides) if overrides else scene


def fresh_output(stem: str, engine: str, folder: Path = Path("runs")) -> Path:
    """runs/<stem>-<engine>-NNN.h5, the first number not taken."""
    for k in range(1, 10_000):
        path = folder / f"{stem}-{engine}-{k:03d}.h5"
        if not path.exists():
            return path
    raise ValueError(f"no free output name under {folder}/; pass --out")


def command_run(args) -> int:
    from .io.h5md import read_initial_state
    from .runner import resume_file, run_to_file

    announce = None if args.quiet else print
    if args.resume:
        if args.scene or args.set or args.initial or args.out:
            raise ValueError("--resume takes the scene, engine and output from the checkpoint: drop SCENE, --set, "
                             "--initial and --out")
        out = Path(args.resume)
        summary = resume_file(out, progress=not args.quiet, announce=announce)
    else:
        scene = load_scene(args.scene, args.set)
        state = None
        if args.initial:
            # the soft MD cores may overlap a little; the event-driven hard cores may not
            tolerance = scene["md"]["max_overlap"] if args.engine == "md" else 1e-9
            state = read_initial_state(args.initial, scene, args.initial_snapshot, DIAMETER * (1 - tolerance))
        stem = Path(args.scene).stem if args.scene else "default"
        out = Path(args.out) if args.out else fresh_output(stem, args.engine)
        summary = run_to_file(scene, args.engine, out, state, progress=not args.quiet, overwrite=args.force,
                              announce=announce)
    print(f"wetmd: output written to {out}")
    for line in summary.lines():
        print(f"  {line}")
    return 0


def command_analyze(args) -> int:
    from .analysis.run import SUMMARY_KEYS, write_report

    out = Path(args.out or (Path(args.runs[0]).with_suffix("").as_posix() + "-analysis"))
    summary = write_report(args.runs, out, starts=args.starts)
    print(f"wetmd: analysis of {len(args.runs)} run(s) written to {out}/summary.md")
    for run in summary["runs"]:
        values = ", ".join(f"{k} = {run.get(k)!s:.8}" for k in SUMMARY_KEYS)
        print(f"  {Path(run['file']).name}: {values}")
    return 0


def command_compare(args) -> int:
    from .compare import compare

    scene = load_scene(args.scene, args.set)
    out = Path(args.out or "compare")
    result = compare(scene, args.seeds, out, tolerance=args.tolerance, progress=not args.quiet,
                     announce=None if args.quiet else print)
    print(f"wetmd: comparison written to {out}/report.md: {result['verdict']} (max relative deviation of T "
          f"{result['max_rel_dev_T']:.3g}, allowed {result['allowed_rel_dev_T']:.3g})")
    return 0


def command_scan(args) -> int:
    from .scan import scan

    scene = load_scene(args.scene, args.set)
    values = [v.strip() for v in args.values.split(",") if v.strip()]
    scene.with_overrides([f"{args.param}={values[0]}"] if values else [])  # a bad key or value fails here, early
    out = Path(args.out or "scan")
    rows = scan(scene, args.param, values, out, engine=args.engine, seeds=args.seeds, scheduler=args.scheduler,
                workers=args.workers, announce=None if args.quiet else print)
    failed = sum(r["status"] == "failed" for r in rows)
    print(f"wetmd: scan of {len(rows)} run(s) written to {out}/scan.md" + (f"; {failed} failed" if failed else ""))
    return 1 if failed else 0


def command_bench(args) -> int:
    from . import bench

    ints = lambda text: [int(x) for x in text.split(",") if x.strip()]  # noqa: E731
    variants = [v for v in args.variants.split(",") if v]
    unknown = set(variants) - set(bench.VARIANTS)
    if unknown or not variants:
        raise ValueError(f"--variants {args.variants!r}: allowed are {', '.join(bench.VARIANTS)} (comma-separated)")
    md_rows = bench.md_throughput(ints(args.sizes), args.steps, args.repeats, args.precision, args.device,
                                  variants, particle_steps=args.particle_steps) if args.sizes else []
    error_rows = bench.rupture_error() if args.rupture_error else []
    ed_rows = bench.ed_throughput(ints(args.ed_sizes)) if args.ed_sizes else []
    lammps_rows, skipped = bench.lammps_throughput(ints(args.lammps_sizes), args.steps, args.repeats,
                                                    particle_steps=args.particle_steps) \
        if args.lammps_sizes else ([], "")
    if skipped:
        print(f"wetmd: LAMMPS comparison skipped: {skipped}")
    out = Path(args.out or "bench")
    bench.write(out, "wetmd " + " ".join(sys.argv[1:]), md_rows, error_rows, ed_rows, lammps_rows, skipped)
    print(f"wetmd: benchmark written to {out}/bench.md")
    return 0


def command_export(args) -> int:
    from .io.h5md import export_xyz

    frames = export_xyz(args.run, args.xyz)
    print(f"wetmd: {frames} frame(s) of {args.run} written to {args.xyz} (extended XYZ)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wetmd", description="Freely cooling wet granular gases.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one simulation (the embedded default scene without SCENE)")
    run.add_argument("scene", nargs="?", help="scene TOML file (default: the embedded default scene)")
    run.add_argument("--engine", choices=ENGINES, default="md", help="md (Warp, default) or ed (event-driven)")
    run.add_argument("--out", help="output H5MD file (default: runs/<scene>-<engine>-NNN.h5)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scene key, e.g. --set system.n_particles=8192 (repeatable)")
    run.add_argument("--initial", metavar="FILE.h5", help="start from a snapshot of an H5MD file")
    run.add_argument("--initial-snapshot", type=int, default=0, metavar="K",
                     help="which snapshot of --initial (default 0, the first; -1 the last)")
    run.add_argument("--resume", metavar="FILE.h5",
                     help="continue the run of FILE.h5 from its checkpoint FILE.h5.checkpoint")
    run.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    run.set_defaults(handler=command_run)
    analyze = sub.add_parser("analyze", help="observables, fits and figures of one or more run files")
    analyze.add_argument("runs", nargs="+", help="H5MD run files of either engine")
    analyze.add_argument("--out", help="output folder (default: <first run>-analysis)")
    analyze.add_argument("--starts", type=int, default=100, help="random starts for the partial clusters")
    analyze.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    analyze.set_defaults(handler=command_analyze)

    comp = sub.add_parser("compare", help="MD against event-driven from the same initial states")
    comp.add_argument("scene", nargs="?", help="scene TOML file (default: the embedded default scene)")
    comp.add_argument("--seeds", type=int, default=2, help="initial states (seeds) to compare, default 2")
    comp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene key")
    comp.add_argument("--out", help="output folder (default: compare)")
    comp.add_argument("--tolerance", type=float, default=0.03, help="allowed relative deviation of T beyond noise")
    comp.add_argument("--quiet", action="store_true", help="no progress bars")
    comp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    comp.set_defaults(handler=command_compare)

    sc = sub.add_parser("scan", help="one run per parameter value (and seed) as Dask tasks")
    sc.add_argument("scene", nargs="?", help="scene TOML file (default: the embedded default scene)")
    sc.add_argument("--param", required=True, help="scene key to scan, e.g. capillary.rupture_distance")
    sc.add_argument("--values", required=True, help="comma-separated values, e.g. 1.01,1.035,1.07")
    sc.add_argument("--engine", choices=ENGINES, default="ed")
    sc.add_argument("--seeds", type=int, default=1)
    sc.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene key")
    sc.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    sc.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core, at most one per run)")
    sc.add_argument("--out", help="output folder (default: scan)")
    sc.add_argument("--quiet", action="store_true")
    sc.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    sc.set_defaults(handler=command_scan)

    be = sub.add_parser("bench", help="MD throughput per variant, two-body error against dt, ED events/s")
    be.add_argument("--sizes", default="1000,8000,64000", help="MD particle counts ('' to skip)")
    be.add_argument("--steps", type=int, default=400, help="steps per timed block")
    be.add_argument("--particle-steps", type=float,
                    help="instead of --steps: about this many particle-steps per block at every N, e.g. 2e7")
    be.add_argument("--repeats", type=int, default=3, help="timed blocks per variant (median)")
    be.add_argument("--precision", choices=["float64", "float32"], default="float64")
    be.add_argument("--device", default="cpu", help="Warp device, e.g. cuda")
    be.add_argument("--rupture-error", action="store_true", help="also the two-body error against dt sweep")
    be.add_argument("--variants", default=",".join(VARIANTS), help="MD variants to time, comma-separated")
    be.add_argument("--ed-sizes", default="", help="event-driven particle counts, e.g. 1000,4096,16384")
    be.add_argument("--lammps-sizes", default="",
                    help="also LAMMPS' gran/hooke against the bare kernel at these N (pip install -e '.[bench]')")
    be.add_argument("--out", help="output folder (default: bench)")
    be.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    be.set_defaults(handler=command_bench)

    ex = sub.add_parser("export", help="snapshots of a run file as extended XYZ (OVITO)")
    ex.add_argument("run", help="H5MD run file")
    ex.add_argument("--xyz", required=True, help="output .xyz file")
    ex.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    ex.set_defaults(handler=command_export)
    return parser


def main(argv: list[str] | None = None) -> int:
    from .simulation import Interrupted, SimulationError

    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except SimulationError as err:
        if args.debug:
            raise
        print(f"wetmd: run stopped: {err}", file=sys.stderr)
        return 3
    except Interrupted as err:
        print(f"wetmd: {err}", file=sys.stderr)
        return 130
    except (ValueError, FileExistsError, OSError) as err:
        if args.debug:
            raise
        print(f"wetmd: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wetmd: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
