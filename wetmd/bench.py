"""Benchmarks: MD throughput per kernel variant, two-body error against dt, event-driven speed.

MD throughput (and LAMMPS beside it) is timed in two regimes, which cost very
differently: ``dilute``, the seeded gas at t = 0 (few particles have neighbours), and
``clustered``, the reference gas at 1.5 t0 (`wetmd.clustered`: every particle in a
cluster, about ten list neighbours and three bridges each), tiled for large N.

Every figure is a ratio or a rate measured side by side in one process: variants are
timed in alternating blocks, so they share the machine's load (these machines are
shared and noisy), and each median comes with the spread of its blocks (`SPREAD_WARNING`).
Each record is appended to ``records.jsonl`` as it is measured; at the end the records go
to ``bench.json`` and the tables to ``bench.md`` and the console.
"""

from __future__ import annotations

import ctypes
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from .kernels.bridge_laws import LAWS
from .md.model import MDModel
from .scene import Scene

VARIANTS = {
    "wet": {},  # the default law (the well)
    "wet_thick": {"capillary": {"film": "thick"}},
    "wet_shell": {"md": {"force_law": "shell"}},  # the smooth square well, a force law, at its own step (t_c / 120)
    "wet_shell_same_step": {"md": {"force_law": "shell", "dt": MDModel.of(Scene.default()).dt}},  # at the well's step
    "dry": {"capillary": {"rupture_energy": 0.0}},
    # the floor of this design: core force only, no walls, no bridges
    "bare": {"capillary": {"rupture_energy": 0.0}, "system": {"boundaries": "periodic"}},
    # slots left in insertion order: what the reorder by cell at each rebuild saves
    "wet_unsorted": {"md": {"spatial_sort": False}},
    # a skin of 0.01 d: the fastest particle crosses half of it in about a step, so grid and list
    # are rebuilt every step (0.001 was thinner than a step's relative motion: bridged pairs
    # left the list unseen, which the run's checks now stop)
    "wet_rebuild_every_step": {"md": {"skin": 0.01}},
}


SPREAD_WARNING = 0.10
"""A median whose timed blocks spread by more than this fraction of it ((max - min) / median)
is flagged: the machine's load changed while it was timed."""

REGIMES = ("dilute", "clustered")
CLUSTERED_SKIPS = {"dry"}
"""Variants not timed in the clustered regime: its reference gas is periodic, so dry is bare."""


def variant_scene(n: int, variant: str, precision: str = "float64", device: str = "cpu",
                  base: Scene | None = None) -> Scene:
    """The benchmark scene of `variant` with n particles: `base` (default: the paper's phi =
    1.95 % gas) with the variant's keys."""
    data = base.to_dict() if base is not None else {}
    data.setdefault("system", {})["n_particles"] = n
    data.setdefault("run", {})["t_unit"] = "time"
    data.setdefault("md", {}).update(precision=precision, device=device)
    for section, keys in VARIANTS[variant].items():
        data.setdefault(section, {}).update(keys)
    return Scene.from_dict(data)


def regime_start(n: int, variant: str, regime: str, precision: str = "float64", device: str = "cpu",
                 reference: int | None = None, announce=None):
    """(scene, state) of `variant` in `regime`: the seeded gas of n particles at t = 0, or the
    clustered reference at the size nearest to n that tiles it (`wetmd.clustered`)."""
    from .initial import initial_state

    if regime == "dilute":
        scene = variant_scene(n, variant, precision, device)
        return scene, initial_state(scene)
    from .clustered import REFERENCE_PARTICLES, clustered, clustered_size

    reference = reference or REFERENCE_PARTICLES
    size = clustered_size(n, reference)
    base, state = clustered(size, reference, announce=announce)
    scene = variant_scene(size, variant, precision, device, base=base)
    if scene.rupture_energy == 0:
        state = state.copy()
        state.bridges = np.zeros((0, 2), dtype=np.int64)
    return scene, state


def block_steps(n: int, steps: int, particle_steps: float | None) -> int:
    """Steps per timed block: `steps`, or about `particle_steps` / n (at least 10) if given."""
    return steps if particle_steps is None else max(10, round(particle_steps / n))


def timed_rate(engine, steps: int) -> float:
    """Particle-steps per second of `steps` steps of `engine` through `advance_to`, the path a
    run takes (device-resident graph blocks; the device synchronised at the end)."""
    start = time.perf_counter()
    engine.advance_to(engine.time + steps * engine.dt)
    return engine.n * steps / (time.perf_counter() - start)


def median_and_spread(rates: list[float]) -> tuple[float, float]:
    """The median of `rates` and their spread (max - min) / median (0 for one block)."""
    median = statistics.median(rates)
    return median, (max(rates) - min(rates)) / median if median > 0 else 0.0


def rate_columns(rates: dict[str, list[float]]) -> dict:
    """The row's columns of each timed name's blocks `rates[name]`: ``<name>_particle_steps_per_s``
    (the median) and ``<name>_spread`` (`median_and_spread`)."""
    columns = {}
    for name, blocks in rates.items():
        columns[f"{name}_particle_steps_per_s"], columns[f"{name}_spread"] = median_and_spread(blocks)
    return columns


def md_throughput(sizes, steps: int = 400, repeats: int = 3, precision: str = "float64", device: str = "cpu",
                  variants=tuple(VARIANTS), announce=print, particle_steps: float | None = None,
                  regimes=REGIMES, reference: int | None = None, record=None) -> list[dict]:
    """Particle-steps per second of each variant at each size in each regime (median of
    `repeats` blocks of `block_steps` steps, with their spread); the clustered regime runs
    at the size nearest to each N that tiles its reference (`reference` particles, default
    1024). Each row goes to `record` (a callable) as it is measured, and a line to `announce`."""
    from .md import MDEngine
    from .md.stepper import EAGER_STEPS, GRAPH_STEPS

    rows = []
    for regime, n in [(regime, n) for regime in regimes for n in sizes]:
        engines = {}
        for variant in variants:
            if regime == "clustered" and variant in CLUSTERED_SKIPS:
                continue
            scene, state = regime_start(n, variant, regime, precision, device, reference, announce)
            engine = MDEngine(scene, state)  # at the stiffness a run from this state takes
            # compiled, past the eager start, graphs captured, caches warm
            engine.advance_to(engine.time + (EAGER_STEPS + 2 * GRAPH_STEPS) * engine.dt)
            engines[variant] = engine
        n = scene.n_particles
        steps_n = block_steps(n, steps, particle_steps)
        rates = {v: [] for v in engines}
        for engine in engines.values():
            engine.event_tally(clear=True)
        for _ in range(repeats):
            for variant, engine in engines.items():
                rates[variant].append(timed_rate(engine, steps_n))
        row = {"regime": regime, "n": n, "steps_per_block": steps_n, **rate_columns(rates),
               "active_fraction": split_active(engines), "bridges_per_particle": bridges_per_particle(engines),
               "wet_dt": engines["wet"].dt if "wet" in engines else float("nan"),
               **well_events_per_step(engines, repeats * steps_n)}
        split_engine = engines.get("wet") or next(iter(engines.values()))
        phases = split_engine.profile()
        for _ in range(steps_n):
            split_engine.step_once()
        split_engine.profile(False)
        total = sum(phases.values())
        row["wet_time_split"] = {phase: seconds / total for phase, seconds in phases.items()}
        row["output_cost_in_steps"] = output_cost(split_engine, total / steps_n)
        base = row.get("bare_particle_steps_per_s")
        for v in engines:
            if base and v != "bare":
                row[f"{v}_over_bare"] = row[f"{v}_particle_steps_per_s"] / base
        if "wet_rebuild_every_step" in variants and "wet" in variants:
            row["verlet_list_gain"] = row["wet_particle_steps_per_s"] / row["wet_rebuild_every_step_particle_steps_per_s"]
            row["wet_steps_per_rebuild"] = engines["wet"].steps_taken / max(1, engines["wet"].rebuilds)
        rows.append(row)
        _report(row, record, announce, f"{regime} N = {n}: " + ", ".join(
            f"{v} {row[f'{v}_particle_steps_per_s'] / 1e6:.3g}" for v in engines) + " [1e6 particle-steps/s]")
    return rows


def _report(row: dict, record, announce, line: str) -> None:
    """`row` to `record` and its one-line summary to `announce`, where given."""
    if record:
        record(row)
    if announce:
        announce(f"wetmd: {line}")


def spread_warnings(md_rows: list[dict], lammps_rows=()) -> list[str]:
    """One line per median whose blocks spread by more than `SPREAD_WARNING`."""
    out = []
    for row in [*md_rows, *lammps_rows]:
        for key, spread in row.items():
            if key.endswith("_spread") and spread > SPREAD_WARNING:
                out.append(f"{key[: -len('_spread')]} at N = {row['n']} ({row['regime']}): its blocks spread by "
                           f"{100 * spread:.0f} % of the median (over {100 * SPREAD_WARNING:.0f} %): the machine's "
                           "load changed; the ratios of this row are uncertain by about as much")
    return out


def well_events_per_step(engines: dict, steps: int) -> dict:
    """The wet engine's events at d_c per step over its timed `steps` (`MDEngine.event_tally`:
    the well law's; zeros for a force law): events, rounds, closure passes and candidates."""
    engine = engines.get("wet")
    if engine is None:
        return {}
    tally = engine.event_tally()
    return {f"wet_{name}_per_step": tally[name] / steps
            for name in ("events", "rounds", "closure_passes", "candidates")}


def split_active(engines: dict) -> float:
    """Fraction of the wet (else the first) engine's particles that have list neighbours now."""
    engine = engines.get("wet") or next(iter(engines.values()))
    return engine.n_active / engine.n


def bridges_per_particle(engines: dict) -> float:
    """Bridges per particle of the wet (else the first) engine now (0 for a dry one)."""
    engine = engines.get("wet") or next(iter(engines.values()))
    return 2.0 * engine.observables()["bridge_count"] / engine.n


def output_cost(engine, seconds_per_step: float) -> dict:
    """What the run loop's output costs, in steps of `engine`: one sample (observables,
    the row written, the re-synchronisation), one snapshot, one checkpoint."""
    import tempfile

    from .io.checkpoint import write_checkpoint
    from .io.h5md import H5MDWriter

    scene = engine.scene
    costs = {}
    with tempfile.TemporaryDirectory() as folder:
        writer = H5MDWriter(Path(folder) / "bench.h5", scene, engine.name)
        for name, action in [
            ("sample", lambda: (writer.write_sample(engine.step, engine.time, engine.observables()),
                                engine.synchronize())),
            ("snapshot", lambda: writer.write_snapshot(engine.state())),
            ("checkpoint", lambda: write_checkpoint(Path(folder) / "bench.checkpoint", scene, engine.name,
                                                    engine.checkpoint(), {"next_sample": 0})),
        ]:
            start = time.perf_counter()
            action()
            engine.wait()
            costs[name] = (time.perf_counter() - start) / seconds_per_step
        writer.close()
    return costs


def output_fraction(costs: dict, scene: Scene) -> float:
    """The fraction of a run of `scene` spent on output, from `output_cost`'s figures."""
    samples = len(scene.sample_times())
    steps = scene.t_end / MDModel.of(scene).dt
    checkpoints = samples / scene["run"]["checkpoint_every"] if scene["run"]["checkpoint_every"] else 1
    work = costs["sample"] * samples + costs["snapshot"] * len(scene.snapshot_times()) + costs["checkpoint"] * checkpoints
    return work / (work + steps)


def rupture_error(fractions=(15, 30, 60, 120, 240), laws=LAWS, films=("thin", "thick"),
                  speeds=(2.1, 3.0, 4.0, 5.5, 7.5, 10.0), announce=print, record=None) -> list[dict]:
    """Two-body work-precision: |energy lost per rupture - dE| against dt = t_c / fraction.

    Head-on pairs at each speed; reports the mean and largest error [dE] and the wall
    time per unit simulated time of the pair (the cost side).
    """
    from .md import MDEngine
    from .state import State

    rows = []
    for film in films:
        for law in laws:
            for fraction in fractions:
                base = Scene.from_dict({
                    "system": {"n_particles": 2, "volume_fraction": 0.0005, "boundaries": "periodic"},
                    "capillary": {"film": film}, "run": {"t_unit": "time", "t_end": 1.0, "sample_interval": 1.0},
                    "md": {"force_law": law},
                })
                t_c = MDModel.of(base).contact_time
                scene = base.replace(md={"dt": t_c / fraction})
                errors, wall, simulated = [], 0.0, 0.0
                for speed in speeds:
                    c = scene.box_length / 2
                    x = np.array([[c - 0.51, c, c], [c + 0.51, c, c]])
                    v = np.array([[speed / 2, 0, 0], [-speed / 2, 0, 0]])
                    engine = MDEngine(scene, State(x, v, scene.box_length))
                    end = 4 * t_c + 0.25 / np.sqrt(speed**2 - 4.0)
                    start = time.perf_counter()
                    engine.advance_to(end)
                    wall += time.perf_counter() - start
                    simulated += end
                    lost = speed**2 / 4 - engine.state().kinetic_energy()
                    errors.append(abs(lost - scene.rupture_energy) / scene.rupture_energy)
                row = {"film": film, "law": law, "dt_fraction": fraction, "dt": t_c / fraction,
                       "mean_error_dE": float(np.mean(errors)), "max_error_dE": float(np.max(errors)),
                       "wall_s_per_time": wall / simulated}
                rows.append(row)
                _report(row, record, announce, f"rupture error, {film} film, {law}, dt = t_c / {fraction}: "
                        f"max {row['max_error_dE']:.2e} dE")
    return rows


def ed_throughput(sizes, t_end: float = 2.0, announce=print, record=None) -> list[dict]:
    """Events per second of the event-driven engine on the phi = 1.95 % gas, early phase."""
    from .ed import EventDrivenEngine
    from .initial import initial_state

    rows = []
    for n in sizes:
        scene = Scene.from_dict({"system": {"n_particles": n}})
        engine = EventDrivenEngine(scene, initial_state(scene))
        engine.advance_to(t_end)
        row = {"n": n, "events": engine.events, "events_per_s": engine.events / engine.wall_time,
               "wall_s_per_time": engine.wall_time / t_end}
        rows.append(row)
        _report(row, record, announce, f"event-driven N = {n}: {row['events_per_s']:.0f} events/s")
    return rows


def start_lammps(cmdargs=("-log", "none", "-screen", "none", "-nocite")):
    """A LAMMPS instance, or (None, why) where the optional `bench` extra is absent or broken."""
    try:
        import lammps
    except ImportError:
        return None, "LAMMPS not installed (pip install -e \".[bench]\")"
    # the LAMMPS wheels link MPICH, which the `mpich` wheel puts in <prefix>/lib, off the loader's path
    mpi = Path(sys.prefix) / "lib" / "libmpi.so.12"
    if mpi.exists():
        ctypes.CDLL(str(mpi), mode=ctypes.RTLD_GLOBAL)
    try:
        instance = lammps.lammps(cmdargs=list(cmdargs))
    except OSError as err:
        return None, f"LAMMPS installed but does not load: {err}"
    if not instance.has_package("GRANULAR"):
        instance.close()
        return None, "this LAMMPS build lacks the GRANULAR package (pair_style gran/hooke)"
    return instance, ""


def lammps_scene(lmp, scene: Scene, state) -> None:
    """The bare scene (periodic, linear core only) in LAMMPS: gran/hooke with no damping or
    friction, unit diameter and mass, the same dt, skin and rebuild criterion."""
    length, n = scene.box_length, scene.n_particles
    for command in [
        "units lj", "atom_style sphere", "boundary p p p", "atom_modify map array",
        f"region box block 0 {length!r} 0 {length!r} 0 {length!r}", "create_box 1 box", "comm_modify vel yes",
    ]:
        lmp.command(command)
    positions = np.mod(state.positions, length)
    lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, positions.ravel().tolist(), state.velocities.ravel().tolist())
    for command in [
        f"set group all diameter 1.0 density {6 / np.pi!r}",  # mass 1
        f"pair_style gran/hooke {scene['md']['stiffness']!r} 0.0 0.0 0.0 0.0 0",
        "pair_coeff * *", f"neighbor {scene['md']['skin']!r} bin", "neigh_modify delay 0 every 1 check yes",
        "fix integrate all nve/sphere", f"timestep {MDModel.of(scene).dt!r}", "run 0",
    ]:
        lmp.command(command)


def lammps_positions(lmp, n: int, length: float) -> np.ndarray:
    """Unwrapped positions by atom id [d] (the box starts at 0)."""
    x = np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3), shape=(3 * n,)).reshape(n, 3)
    image = np.ctypeslib.as_array(lmp.gather_atoms("image", 0, 1), shape=(n,)).astype(np.int64)
    # LAMMPS packs the image flags of x, y, z in 10 bits each, offset by 512
    flags = np.stack([(image & 1023) - 512, ((image >> 10) & 1023) - 512, (image >> 20) - 512], axis=1)
    return x + flags * length


CHECK_STEPS = 300  # steps over which LAMMPS and wetmd must agree to rounding


def lammps_throughput(sizes, steps: int = 400, repeats: int = 3, announce=print,
                      particle_steps: float | None = None, regimes=REGIMES,
                      reference: int | None = None, record=None) -> tuple[list[dict], str]:
    """LAMMPS' gran/hooke against wetmd's bare kernel on the same positions (each regime's),
    one core, timed in alternating blocks; first, the largest position difference between
    them after CHECK_STEPS steps (rounding only, if the scenes are the same). Returns
    (rows, why skipped or "")."""
    from .md import MDEngine

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    rows = []
    for regime, n in [(regime, n) for regime in regimes for n in sizes]:
        lmp, why = start_lammps()
        if lmp is None:
            return rows, why
        scene, state = regime_start(n, "bare", regime, reference=reference, announce=announce)
        n = scene.n_particles
        steps_n = block_steps(n, steps, particle_steps)
        lammps_scene(lmp, scene, state)
        engine = MDEngine(scene, state)
        # same scene: both follow the same trajectories over a short stretch (a chaotic gas
        # amplifies rounding differences by e per few collision times, so only a short one)
        lammps_start = lammps_positions(lmp, n, scene.box_length)
        lmp.command(f"run {CHECK_STEPS} pre no post no")
        for _ in range(CHECK_STEPS):
            engine.step_once()
        final = engine.state()
        moved_lammps = lammps_positions(lmp, n, scene.box_length) - lammps_start
        deviation = np.max(np.abs(moved_lammps - (final.unwrapped_positions() - state.unwrapped_positions())))
        collided = int(np.any(final.velocities != state.velocities, axis=1).sum())
        rates = {"lammps": [], "wetmd_bare": []}
        for _ in range(repeats):
            start = time.perf_counter()
            lmp.command(f"run {steps_n} pre no post no")
            rates["lammps"].append(n * steps_n / (time.perf_counter() - start))
            rates["wetmd_bare"].append(timed_rate(engine, steps_n))
        lmp.close()
        row = {"regime": regime, "n": n, "steps_per_block": steps_n, **rate_columns(rates),
               "check_steps": CHECK_STEPS, "max_position_difference": float(deviation),
               "particles_that_collided": collided}
        row["wetmd_bare_over_lammps"] = row["wetmd_bare_particle_steps_per_s"] / row["lammps_particle_steps_per_s"]
        rows.append(row)
        _report(row, record, announce, f"LAMMPS {regime} N = {n}: wetmd bare / LAMMPS "
                f"{row['wetmd_bare_over_lammps']:.3g}")
    return rows, ""


RATIOS = [  # (numerator, denominator, what the ratio shows)
    ("dry", "bare", "walls on (and the dry path) against the bare floor"),
    ("wet", "dry", "bridges on"),
    ("wet_thick", "wet", "thick against thin film"),
    ("wet", "wet_unsorted", "reorder by cell at rebuilds"),
]


REGIME_TITLES = {
    "dilute": "the dilute gas at t = 0",
    "clustered": "the clustered gas at 1.5 t0 (the event-driven reference, periodic, tiled for large N)",
}


def md_tables(regime: str, md_rows: list[dict]) -> list[str]:
    """The Markdown tables of one regime's MD rows: rates, ratios, time split and output cost."""
    variants = [k[: -len("_particle_steps_per_s")] for k in md_rows[0] if k.endswith("_particle_steps_per_s")]
    lines = [f"## MD particle-steps per second [1e6]: {REGIME_TITLES[regime]}", "",
             "Medians of the timed blocks, with their spread (max - min) / median where it is 1 % or more; "
             "`wet` is the default law (the well).", "",
             "| N | " + " | ".join(variants) + " | Verlet list gain | with neighbours | bridges per particle | "
             "wet dt [tau] | wet events / step | wet rounds / step |",
             "|" + " --- |" * (len(variants) + 7)]
    nan = float("nan")
    for row in md_rows:
        cells = [f"{row[f'{v}_particle_steps_per_s'] / 1e6:.2f}" + _spread_note(row, v) for v in variants]
        lines.append(f"| {row['n']} | " + " | ".join(cells) + f" | {row.get('verlet_list_gain', nan):.2f} | "
                     f"{row.get('active_fraction', nan):.2f} | {row.get('bridges_per_particle', nan):.2f} | "
                     f"{row.get('wet_dt', nan):.3g} | {row.get('wet_events_per_step', nan):.3g} | "
                     f"{row.get('wet_rounds_per_step', nan):.3g} |")
    rate = lambda row, v: row.get(f"{v}_particle_steps_per_s")  # noqa: E731
    shown = [(a, b, why) for a, b, why in RATIOS if a in variants and b in variants]
    if shown:
        lines += ["", "Ratios of particle-steps per second (same run, alternating blocks):", "",
                  "| N | " + " | ".join(f"{a} / {b} ({why})" for a, b, why in shown) + " |",
                  "|" + " --- |" * (len(shown) + 1)]
        lines += [f"| {row['n']} | " + " | ".join(f"{rate(row, a) / rate(row, b):.2f}" for a, b, _ in shown) + " |"
                  for row in md_rows]
    default = Scene.default()
    lines += ["", "Time split of the wet step (fractions), and the output: one sample / snapshot / checkpoint "
              f"in steps, and the share of a default-scene run ({len(default.sample_times())} samples, "
              f"{len(default.snapshot_times())} snapshots) at that N:", "",
              "| N | " + " | ".join(md_rows[0]["wet_time_split"]) + " | sample | snapshot | checkpoint | "
              "output share |", "|" + " --- |" * 8]
    for row in md_rows:
        cost = row["output_cost_in_steps"]
        share = output_fraction(cost, default.replace(system={"n_particles": row["n"]}))
        lines.append(f"| {row['n']} | " + " | ".join(f"{v:.2f}" for v in row["wet_time_split"].values())
                     + f" | {cost['sample']:.0f} | {cost['snapshot']:.0f} | {cost['checkpoint']:.0f} | "
                     f"{share:.1e} |")
    return lines + [""]


def _spread_note(row: dict, variant: str) -> str:
    """" +-x %" for a spread of 1 % or more ((max - min) / median of the blocks), with a "!" above
    `SPREAD_WARNING`; "" below 1 %."""
    spread = row.get(f"{variant}_spread", 0.0)
    return f" ±{100 * spread:.0f} %" + (" !" if spread > SPREAD_WARNING else "") if spread >= 0.01 else ""


class Records:
    """``records.jsonl`` in the output folder: each measured row appended as one JSON line
    (nothing lost where a long benchmark is killed)."""

    def __init__(self, out: str | Path, command: str):
        self.path = Path(out) / "records.jsonl"
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text(json.dumps({"command": command}) + "\n")

    def __call__(self, row: dict) -> None:
        with self.path.open("a") as f:
            f.write(json.dumps(row) + "\n")


def write(out: str | Path, command: str, md_rows, error_rows, ed_rows, lammps_rows=(), lammps_skipped="") -> str:
    """bench.json and bench.md in `out`; returns the text of bench.md (the tables)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(
        {"command": command, "md_throughput": md_rows, "rupture_error": error_rows, "ed_throughput": ed_rows,
         "lammps": list(lammps_rows), "lammps_skipped": lammps_skipped},
        indent=1) + "\n")
    lines = ["# wetmd bench", "", f"Command: `{command}`", ""]
    warnings = spread_warnings(md_rows, lammps_rows)
    lines += [f"**Warning: {w}.**" for w in warnings] + ([""] if warnings else [])
    for regime in dict.fromkeys(row["regime"] for row in md_rows):
        lines += md_tables(regime, [row for row in md_rows if row["regime"] == regime])
    if lammps_rows or lammps_skipped:
        lines += ["## LAMMPS gran/hooke against wetmd's bare kernel (same scene, one core)", ""]
        if lammps_skipped:
            lines += [f"Skipped: {lammps_skipped}.", ""]
        else:
            lines += ["| regime | N | LAMMPS [1e6 particle-steps/s] | wetmd bare [1e6] | wetmd / LAMMPS | "
                      f"max position difference after {CHECK_STEPS} steps [d] |", "| --- | --- | --- | --- | --- | --- |"]
            lines += [f"| {r['regime']} | {r['n']} | {r['lammps_particle_steps_per_s'] / 1e6:.2f}"
                      f"{_spread_note(r, 'lammps')} | {r['wetmd_bare_particle_steps_per_s'] / 1e6:.2f}"
                      f"{_spread_note(r, 'wetmd_bare')} | {r['wetmd_bare_over_lammps']:.2f} | "
                      f"{r['max_position_difference']:.1e} |" for r in lammps_rows]
            lines.append("")
    if error_rows:
        lines += ["## Two-body rupture error against dt", "", "| film | law | dt = t_c / k | mean |error| [dE] | "
                  "max |error| [dE] | wall s per unit time |", "| --- | --- | --- | --- | --- | --- |"]
        lines += [f"| {r['film']} | {r['law']} | {r['dt_fraction']} | {r['mean_error_dE']:.2e} | "
                  f"{r['max_error_dE']:.2e} | {r['wall_s_per_time']:.3g} |" for r in error_rows]
        lines.append("")
    if ed_rows:
        lines += ["## Event-driven events per second (t < 2, dilute phase)", "", "| N | events/s |", "| --- | --- |"]
        lines += [f"| {r['n']} | {r['events_per_s']:.0f} |" for r in ed_rows]
        lines.append("")
    text = "\n".join(lines)
    (out / "bench.md").write_text(text)
    return text
