"""The `wetmd` command line.

    wetmd run [SCENE.toml] [--engine md|ed] [--out FILE.h5md] [--set key=value ...]
              [--initial FILE.h5md [--initial-snapshot K] [--match-temperature]] [--force] [--quiet] [--debug]
    wetmd run --resume FILE.h5md
    wetmd scene [SCENE.toml] [--set key=value ...] [--resolved]
    wetmd analyze RUN.h5md [RUN.h5md ...] [--out DIR] [--starts K] [--force]
    wetmd compare [SCENE.toml] [--seeds K] [--out DIR]
    wetmd scan [SCENE.toml] --param KEY --values V1,V2,... [--engine md|ed] [--scheduler ADDRESS] [--out DIR]
    wetmd bench [--sizes N1,N2] [--variants V1,V2] [--rupture-error] [--ed-sizes N1,N2]
                [--lammps-sizes N1,N2] [--device cuda] [--out DIR]
    wetmd export RUN.h5md --xyz FILE.xyz [--force]

Exit status: 0 done; 1 `compare` found the engines differ, or a `scan` run failed;
2 bad input (a one-line message, no traceback unless ``--debug``); 3 a run stopped
as untrustworthy; 130 interrupted. ``--quiet`` prints nothing but errors.
"""

from __future__ import annotations

import argparse
import math
import re
import shlex
import sys
from importlib.metadata import version
from pathlib import Path

from .bench import VARIANTS
from .io.h5md import EXTENSION
from .scene import ENGINES, Scene


def load_scene(path: str | None, overrides: list[str], engines: tuple[str, ...] = ()) -> Scene:
    """The scene file `path` (the default scene without one) with `--set` `overrides`
    applied, checked by the models of `engines` too (their own keys), before any work."""
    from .runner import model_class

    scene = Scene.load(path) if path else Scene.default()
    scene = scene.with_overrides(overrides) if overrides else scene
    for engine in engines:
        model_class(engine).of(scene)
    return scene


def resolved_scene(scene: Scene) -> str:
    """The scene as TOML, each key with what it allows as a comment, the MD defaults it
    leaves open filled in as comments, and the derived values: what `wetmd scene
    --resolved` prints (a scene file still)."""
    import tomli_w

    from .md.model import MDModel
    from .scene import SCHEMA

    model = MDModel.of(scene)
    resolved = {("md", "dt"): model.dt, ("md", "shell_width"): model.shell_width}
    lines = []
    for section, keys in SCHEMA.items():
        lines.append(f"[{section}]")
        for name, key in keys.items():
            value = scene[section][name]
            meaning = key.allowed or ", ".join(map(repr, key.choices))
            if scene.physical_bridge and section == "capillary" and name in ("rupture_distance", "rupture_energy"):
                lines.append(f"# {name} = {getattr(scene, name):.6g}  (set by the physical bridge); {meaning}")
            elif value is None:
                shown = f"{resolved[section, name]!r}  (default, resolved)" if (section, name) in resolved else \
                    "(default, resolved by the engine)"
                lines.append(f"# {name} = {shown}; {meaning}")
            else:
                lines.append(f"{tomli_w.dumps({name: value}).strip():<40} # {meaning}")
        lines.append("")
    text = "\n".join(lines)
    steps = model.steps_to(scene.t_end)
    softest = model.stiffness_level(model.adaptive_floor * scene.rupture_energy)
    source = "the physical bridge's" if scene.physical_bridge else "the keys'"
    derived = [
        (f"rupture distance d_c [d] ({source})", scene.rupture_distance),
        (f"rupture energy dE [{scene.energy_unit}] ({source})", scene.rupture_energy),
        ("T0 / dE", scene["system"]["temperature"] / scene.rupture_energy if scene.rupture_energy else math.inf),
        ("box edge L [d]", scene.box_length),
        ("number density n [1/d^3]", scene.number_density),
        ("g(d)", scene.contact_value),
        ("t0 (early law) [tau]", scene.t0),
        ("t_end [tau]", scene.t_end),
        ("samples", len(scene.sample_times())),
        ("snapshots", len(scene.snapshot_times())),
        ("MD contact time at t = 0 [tau]", model.contact_time),
        ("MD time step at t = 0 [tau]", model.dt),
        ("MD bridge formation distance [d]", model.formation_distance),
        ("MD bridge rupture distance [d]", model.rupture_distance),
    ]
    lines = ["# derived (not scene keys)"] + [f"#   {name} = {value:.6g}" for name, value in derived]
    if softest:
        lines.append(f"#   MD steps to t_end: at most {steps} (the core at the scene's stiffness), at least "
                     f"{math.ceil(steps / 2 ** (softest / 2))} (the adaptive core at its softest, level {softest})")
    else:
        lines.append(f"#   MD steps to t_end = {steps}")
    note = scene.regime_note()
    if note:
        lines.append(f"# note: {note}")
    return text + "\n".join(lines) + "\n"


def run_stem(scene_path: str | None, overrides: list[str]) -> str:
    """The name of a run's default output before its engine and number: the scene file's
    stem (``default`` without one), then each ``--set`` as key-value, e.g.
    ``default-film-thick`` for ``--set capillary.film=thick`` (at most 80 characters)."""
    parts = [Path(scene_path).stem if scene_path else "default"]
    for item in overrides:
        name, _, value = item.partition("=")
        parts.append(f"{name.strip().rpartition('.')[2]}-{value.strip()}")
    return re.sub(r"[^A-Za-z0-9._=-]+", "_", "-".join(parts))[:80]


def fresh_output(stem: str, engine: str, folder: Path = Path("runs")) -> Path:
    """runs/<stem>-<engine>-NNN.h5md, the first number not taken."""
    for k in range(1, 10_000):
        path = folder / f"{stem}-{engine}-{k:03d}{EXTENSION}"
        if not path.exists():
            return path
    raise ValueError(f"no free output name under {folder}/; pass --out")


def given_keys(path: str | None, overrides: list[str]) -> set[str]:
    """The ``section.key`` names that the scene file `path` or the `overrides` set."""
    import tomllib

    keys = {item.partition("=")[0].strip() for item in overrides}
    if path:
        try:
            data = tomllib.loads(Path(path).read_text())
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            return keys  # Scene.load has named the problem already
        keys |= {f"{section}.{key}" for section, table in data.items() if isinstance(table, dict) for key in table}
    return keys


def command_run(args) -> int:
    from .handoff import soft_sphere_state
    from .initial import Source, snapshot_state
    from .runner import is_complete, resume_file, run_to_file

    announce = None if args.quiet else print
    if args.resume:
        if args.scene or args.set or args.initial or args.out:
            raise ValueError("--resume takes the scene, engine and output from the checkpoint: drop SCENE, --set, "
                             "--initial and --out")
        out = Path(args.resume)
        if is_complete(out):
            if announce:
                announce(f"wetmd: {out} is already complete; nothing to resume")
            return 0
        summary = resume_file(out, progress=not args.quiet, announce=announce)
    else:
        state = None
        if args.match_temperature and not (args.initial and args.engine == "md"):
            raise ValueError("--match-temperature: needs --initial and --engine md (it fits a hard-sphere state "
                             "to the MD's soft cores)")
        taken = []  # the source's N, phi, boundaries and T0 the user leaves open
        if args.initial:
            source = Source.read(args.initial, args.initial_snapshot)
            taken = source.taken(given_keys(args.scene, args.set))
        scene = load_scene(args.scene, taken + args.set, (args.engine,))  # one load, one check
        if args.initial:
            scene.sample_times(source.time)  # a state at or after the run's end: refused before any work
            state, moved, ruptured = snapshot_state(args.initial, scene, args.engine, args.initial_snapshot)
            if announce and taken:
                announce("wetmd: from --initial: " + source.describe(taken))
            if announce and (moved or ruptured):
                announce(f"wetmd: for the hard spheres, {moved} overlapping pair(s) moved apart to contact and "
                         f"{ruptured} bridge(s) beyond d_c ruptured (booked, dE each)")
            if args.match_temperature:
                kinetic = state.kinetic_energy()
                state, factor = soft_sphere_state(state, scene)
                if announce:
                    announce(f"wetmd: velocities scaled by {factor:.5f} for T = {state.temperature():.6g} dE in the "
                             f"MD: {(factor**2 - 1) * kinetic:.6g} dE of kinetic energy added for its potential "
                             "energy")
            elif announce and args.engine == "md" and source.engine == "ed":
                announce("wetmd: an event-driven snapshot holds no potential energy; the MD takes its share from "
                         "the kinetic energy (in a clustered gas up to a tenth): --match-temperature starts it at "
                         "the snapshot's temperature")
        out = Path(args.out) if args.out else fresh_output(run_stem(args.scene, args.set), args.engine)
        summary = run_to_file(scene, args.engine, out, state, progress=not args.quiet, overwrite=args.force,
                              announce=announce)
    if not args.quiet:
        print(f"wetmd: output written to {out}")
        for line in summary.lines():
            print(f"  {line}")
    return 0


def command_scene(args) -> int:
    scene = load_scene(args.scene, args.set, ENGINES)
    print(resolved_scene(scene) if args.resolved else scene.to_toml(), end="")
    return 0


def command_analyze(args) -> int:
    from .analysis.run import SUMMARY_KEYS, write_report

    out = Path(args.out or (Path(args.runs[0]).with_suffix("").as_posix() + "-analysis"))
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} is a file; the analysis needs a folder: name another --out")
    if (out / "summary.json").exists() and not args.force:
        raise FileExistsError(f"{str(out)!r} already holds an analysis; pass --force to overwrite it")
    runs = write_report(args.runs, out, starts=args.starts)
    print(f"wetmd: analysis of {len(args.runs)} run(s) written to {out}/summary.md")
    for run in runs:
        values = ", ".join(f"{k} = {run.describe(k)}" for k in SUMMARY_KEYS)
        print(f"  {run.name}: {values}")
        note = run.status_note()
        if note:
            print(f"wetmd: warning: {run.name}: {note}", file=sys.stderr)
    return 0


def command_compare(args) -> int:
    from .compare import compare, verdict_line

    scene = load_scene(args.scene, args.set, ENGINES)
    out = Path(args.out)
    result = compare(scene, args.seeds, out, tolerance=args.tolerance, t0_tolerance=args.t0_tolerance,
                     progress=not args.quiet, announce=None if args.quiet else print)
    if not args.quiet:
        print(f"wetmd: comparison written to {out}/report.md: {verdict_line(result)}")
    return 1 if result["verdict"] == "differ" else 0


def command_scan(args) -> int:
    from .runner import model_class
    from .scan import scan

    scene = load_scene(args.scene, args.set)
    values = [v.strip() for v in args.values.split(",") if v.strip()]
    for value in values:  # a bad key or value fails here, early, naming the flags it came from
        variant = scene.with_overrides([f"{args.param}={value}"], source="--param/--values")
        try:
            model_class(args.engine).of(variant)
        except ValueError as err:
            raise ValueError(f"--param/--values {args.param}={value}: {err}") from None
    out = Path(args.out)
    rows = scan(scene, args.param, values, out, engine=args.engine, seeds=args.seeds, scheduler=args.scheduler,
                workers=args.workers, announce=None if args.quiet else print)
    failed = sum(r["status"] == "failed" for r in rows)
    if not args.quiet or failed:
        print(f"wetmd: scan of {len(rows)} run(s) written to {out}/scan.md" + (f"; {failed} failed" if failed else ""),
              file=sys.stderr if failed else sys.stdout)
    return 1 if failed else 0


def particle_counts(flag: str, text: str) -> list[int]:
    """The comma-separated particle counts of `flag` (e.g. ``--sizes 1000,8192``); a ValueError
    naming the flag for anything but integers >= 2."""
    try:
        counts = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        counts = None
    if counts is None or any(n < 2 for n in counts):
        raise ValueError(f"{flag} {text!r}: allowed are comma-separated particle counts >= 2, e.g. 1000,8192")
    return counts


def command_bench(args) -> int:
    from . import bench

    sizes, ed_sizes, lammps_sizes = (particle_counts(flag, text) for flag, text in (
        ("--sizes", args.sizes), ("--ed-sizes", args.ed_sizes), ("--lammps-sizes", args.lammps_sizes)))
    variants = [v for v in args.variants.split(",") if v]
    unknown = set(variants) - set(bench.VARIANTS)
    if unknown or not variants:
        raise ValueError(f"--variants {args.variants!r}: allowed are {', '.join(bench.VARIANTS)} (comma-separated)")
    regimes = [r for r in args.regimes.split(",") if r]
    if not regimes or set(regimes) - set(bench.REGIMES):
        raise ValueError(f"--regimes {args.regimes!r}: allowed are {', '.join(bench.REGIMES)} (comma-separated)")
    out = Path(args.out)
    command = "wetmd " + shlex.join(args.argv)
    record = bench.Records(out, command)
    md_rows = bench.md_throughput(sizes, args.steps, args.repeats, args.precision, args.device,
                                  variants, particle_steps=args.particle_steps, regimes=regimes,
                                  reference=args.clustered_reference, record=record) if sizes else []
    error_rows = bench.rupture_error(record=record) if args.rupture_error else []
    ed_rows = bench.ed_throughput(ed_sizes, record=record) if ed_sizes else []
    lammps_rows, skipped = bench.lammps_throughput(lammps_sizes, args.steps, args.repeats,
                                                    particle_steps=args.particle_steps, regimes=regimes,
                                                    reference=args.clustered_reference, record=record) \
        if lammps_sizes else ([], "")
    if skipped:
        print(f"wetmd: LAMMPS comparison skipped: {skipped}")
    tables = bench.write(out, command, md_rows, error_rows, ed_rows, lammps_rows, skipped)
    print("\n" + tables)
    for warning in bench.spread_warnings(md_rows, lammps_rows):
        print(f"wetmd: warning: {warning}", file=sys.stderr)
    print(f"wetmd: benchmark written to {out}/bench.md (records in {out}/bench.json, {out}/records.jsonl)")
    return 0


def command_export(args) -> int:
    from .export import export_xyz

    frames = export_xyz(args.run, args.xyz, overwrite=args.force)
    print(f"wetmd: {frames} frame(s) of {args.run} written to {args.xyz} (extended XYZ)")
    return 0


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that keeps the descriptions' line breaks and shows an option's default once:
    where it has one (not None, not a flag's False) and its help text names none."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if default is None or default is False or default == argparse.SUPPRESS or default == [] or "default" in text:
            return text
        if action.option_strings or action.nargs in (argparse.OPTIONAL, argparse.ZERO_OR_MORE):
            return f"{text} (default: %(default)s)"
        return text


def _command(sub, name: str, summary: str, description: str, handler) -> argparse.ArgumentParser:
    command = sub.add_parser(name, help=summary, description=f"{summary}.\n\n{description}",
                             formatter_class=_HelpFormatter)
    command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                         help="show tracebacks instead of one-line errors")
    command.set_defaults(handler=handler)
    return command


def _scene_arguments(command: argparse.ArgumentParser) -> None:
    command.add_argument("scene", nargs="?", help="scene TOML file (it must exist); the keys it leaves out take "
                                                  "their values from the built-in scene, which runs without SCENE "
                                                  "(`wetmd scene` prints it)")
    command.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                         help="override a scene key, e.g. --set system.n_particles=8192 (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wetmd", description=__doc__.split("\n\n")[0],
                                     formatter_class=_HelpFormatter)
    parser.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    parser.add_argument("--version", action="version", version=f"wetmd {version('wetmd')}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = _command(sub, "run", "Run one simulation into an H5MD file",
                   "Without SCENE the embedded default scene runs (the paper's thin-film gas, N = 1000, to t0).\n"
                   "A progress bar shows simulated time, its rate and the time left; a checkpoint\n"
                   "FILE.checkpoint is kept so that `--resume` continues a killed run.", command_run)
    _scene_arguments(run)
    run.add_argument("--engine", choices=ENGINES, default=ENGINES[0], help="md (Warp soft spheres) or ed (event-driven)")
    run.add_argument("--out", help=f"output H5MD file (default: runs/<scene>-<engine>-NNN{EXTENSION})")
    run.add_argument("--initial", metavar="FILE", help="start from a snapshot of an H5MD file (either engine); the run "
                     "continues its time, from the snapshot's t to run.t_end")
    run.add_argument("--initial-snapshot", type=int, default=0, metavar="K",
                     help="which snapshot of --initial (0 the first, -1 the last)")
    run.add_argument("--match-temperature", action="store_true",
                     help="with --engine md and an event-driven --initial: scale the velocities once so that the "
                     "MD's potential energy (soft cores, rupture shells) does not come out of the kinetic energy "
                     "(wetmd.handoff.soft_sphere_state; for a clustered state past t0)")
    run.add_argument("--resume", metavar="FILE", help="continue the run of FILE from its checkpoint FILE.checkpoint")
    run.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    run.add_argument("--quiet", action="store_true", help="print nothing but errors")

    scene = _command(sub, "scene", "Print a scene as TOML",
                     "Prints the embedded default scene, or SCENE with --set applied, as a scene file\n"
                     "to edit and pass back (`wetmd scene > my.toml`). --resolved adds every default\n"
                     "and the derived values (box edge, t0, MD time step and shell width).", command_scene)
    _scene_arguments(scene)
    scene.add_argument("--resolved", action="store_true", help="every key with its default, and the derived values")

    analyze = _command(sub, "analyze", "Analyse run files: fits, clusters, figures",
                       "Cooling laws (t0, late-law gamma), clusters per snapshot, energy partition,\n"
                       "fractal dimensions and coordination; summary.json, summary.md and PNG figures,\n"
                       "several runs on shared axes.", command_analyze)
    analyze.add_argument("runs", nargs="+", metavar="RUN", help="H5MD run files of either engine")
    analyze.add_argument("--out", help="output folder (default: <first run>-analysis)")
    analyze.add_argument("--starts", type=int, default=100, help="random starts for the partial clusters")
    analyze.add_argument("--force", action="store_true", help="overwrite an earlier analysis in --out")

    comp = _command(sub, "compare", "MD against event-driven from the same initial states",
                    "Runs both engines from each seed's initial state and compares T(t) and the fitted t0\n"
                    "pair by pair (MD / ED - 1 per seed): the mean deviation of T over the window, its\n"
                    "largest excursion, and t0, each with its Student-t 95 % interval on seeds - 1 degrees\n"
                    "of freedom. 'differ' where an interval lies wholly beyond its tolerance (exit status\n"
                    "1), else 'agree'; with one seed there is no interval and no verdict.", command_compare)
    _scene_arguments(comp)
    comp.add_argument("--seeds", type=int, default=3, help="initial states (seeds) to compare")
    comp.add_argument("--out", default="compare", help="output folder")
    comp.add_argument("--tolerance", type=float, default=0.03,
                      help="allowed relative deviation of T's window mean (its largest excursion: twice this)")
    comp.add_argument("--t0-tolerance", type=float, default=0.03, help="allowed relative deviation of t0")
    comp.add_argument("--quiet", action="store_true", help="print nothing but errors")

    sc = _command(sub, "scan", "One run per parameter value (and seed), as Dask tasks",
                  "Runs on a LocalCluster (one worker per core) or a running scheduler. A rerun skips\n"
                  "complete runs, resumes interrupted ones from their checkpoints and retries failed ones.",
                  command_scan)
    _scene_arguments(sc)
    sc.add_argument("--param", required=True, help="scene key to scan, e.g. capillary.rupture_distance")
    sc.add_argument("--values", required=True, help="comma-separated values, e.g. 1.01,1.035,1.07")
    sc.add_argument("--engine", choices=ENGINES, default=ENGINES[0], help="md (Warp soft spheres) or ed (event-driven), "
                    "for every run")
    sc.add_argument("--seeds", type=int, default=1, help="seeds per value (system.seed, system.seed + 1, ...)")
    sc.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    sc.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core, at most one per run)")
    sc.add_argument("--out", default="scan", help="output folder")
    sc.add_argument("--quiet", action="store_true", help="print nothing but errors")

    be = _command(sub, "bench", "Throughput and accuracy benchmarks",
                  "MD particle-steps per second per variant and N, the two-body rupture error against dt,\n"
                  "event-driven events per second, and LAMMPS side by side (optional extra).", command_bench)
    be.add_argument("--sizes", default="1000,8000,64000", help="MD particle counts ('' to skip)")
    be.add_argument("--steps", type=int, default=400, help="steps per timed block")
    be.add_argument("--particle-steps", type=float,
                    help="instead of --steps: about this many particle-steps per block at every N, e.g. 2e7")
    be.add_argument("--repeats", type=int, default=3, help="timed blocks per variant (median)")
    be.add_argument("--precision", choices=["float64", "float32"], default="float64", help="MD floating point")
    be.add_argument("--device", default="cpu", help="Warp device, e.g. cuda")
    be.add_argument("--rupture-error", action="store_true", help="also the two-body error against dt sweep")
    be.add_argument("--variants", default=",".join(VARIANTS), help="MD variants to time, comma-separated")
    be.add_argument("--regimes", default="dilute,clustered",
                    help="dilute (the gas at t = 0) and/or clustered (the reference gas at 1.5 t0, made once by the "
                         "event-driven engine, a few minutes, cached in ~/.cache/wetmd/clustered; at the nearest N "
                         "= 1024 k^3)")
    be.add_argument("--clustered-reference", type=int, default=1024, metavar="N",
                    help="particles of the clustered reference state, tiled k^3 times for large N")
    be.add_argument("--ed-sizes", default="", help="event-driven particle counts, e.g. 1000,4096,16384")
    be.add_argument("--lammps-sizes", default="",
                    help="also LAMMPS' gran/hooke against the bare kernel at these N (pip install -e '.[bench]')")
    be.add_argument("--out", default="bench", help="output folder")

    ex = _command(sub, "export", "Snapshots of a run as extended XYZ (OVITO, ASE)",
                  "One frame per snapshot: positions, velocities, mass, radius, bridges and cluster\n"
                  "of every particle (columns listed in docs/output.md).", command_export)
    ex.add_argument("run", help="H5MD run file")
    ex.add_argument("--xyz", required=True, help="output .xyz file")
    ex.add_argument("--force", action="store_true", help="overwrite an existing --xyz file")
    return parser


def main(argv: list[str] | None = None) -> int:
    from .errors import Interrupted, SimulationError

    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.argv = argv  # the command line as given, for the reports that record it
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
        named = isinstance(err, OSError) and err.filename and err.strerror
        print(f"wetmd: error: {f'{err.filename!r}: {err.strerror}' if named else err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wetmd: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
