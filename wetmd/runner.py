"""One simulation from a scene to a finished H5MD file: what `wetmd run`, `compare` and `scan` share."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from .errors import SimulationError
from .guards import GUARD_KEYS, Guards
from .io.checkpoint import checkpoint_path, read_checkpoint
from .io.h5md import H5MDWriter, RunFile
from .scene import ENGINES, Scene
from .state import State


def engine_class(name: str):
    """The engine class for `name` ('md' or 'ed'), imported on demand (Warp only for 'md')."""
    if name == "md":
        from .md import MDEngine

        return MDEngine
    if name == "ed":
        from .ed import EventDrivenEngine

        return EventDrivenEngine
    raise ValueError(f"engine {name!r}: allowed are {', '.join(ENGINES)}")


def run_to_file(scene: Scene, engine: str, out: str | Path, state: State | None = None, progress: bool = False,
                overwrite: bool = False, announce=None):
    """Run `engine` on `scene` (from `state`, else the scene's seeded initial state) into `out`.

    Checkpoints go to ``out.checkpoint``. Returns the run's `Summary`.
    """
    from . import simulation
    from .initial import initial_state

    state = initial_state(scene) if state is None else state
    scene.sample_times(state.time)  # a state at or after the run's end: a ValueError before any file is made
    sim = engine_class(engine)(scene, state)
    with H5MDWriter(out, scene, engine, metadata=sim.metadata(), overwrite=overwrite) as writer:
        if announce:
            announce(f"wetmd: {engine} run of {scene!r} to t = {scene.t_end:.6g} (t0 = {scene.t0:.6g}, "
                     f"{scene.temperature_in_dE()}), output {out}")
            note = scene.regime_note()
            if note:
                announce(f"wetmd: note: {note}")
        return simulation.run(sim, scene, writer, progress=progress, checkpoint=checkpoint_path(out))


def covers(made: Scene, wanted: Scene, engine: str) -> bool:
    """True if a run of `engine` made (or begun) with scene `made` is a run of `wanted`: the
    same keys that `engine` reads (`Scene.read_by`) but for the MD's guards (`GUARD_KEYS`), and the
    guards of `made` no looser than `wanted`'s (a run that kept within a stricter guard
    keeps within the looser one)."""
    a, b = made.read_by(engine), wanted.read_by(engine)
    looser = [a["md"].pop(key) > b["md"].pop(key) for key in GUARD_KEYS] if "md" in a else []
    return not any(looser) and a == b


def resume_file(out: str | Path, progress: bool = False, announce=None, scene: Scene | None = None):
    """Continue the run of `out` from its checkpoint; returns the run's `Summary`. Given a
    `scene` that the checkpoint's `covers`, the run goes on under its guards (a run that
    stopped on a guard continues under a looser one), and the file records it."""
    from . import simulation

    checkpoint = checkpoint_path(out)
    saved_scene, engine, saved, driver = read_checkpoint(checkpoint)
    if scene is None:
        scene = saved_scene
    elif not covers(saved_scene, scene, engine):
        raise ValueError(f"{str(out)!r}: its checkpoint is of another scene; it cannot continue as this one")
    sim = engine_class(engine).restore(scene, saved)
    with H5MDWriter.reopen(out, int(driver["step"])) as writer:
        writer.record_scene(scene)
        if announce:
            announce(f"wetmd: resuming {engine} run {out} at t = {sim.time:.6g} of {scene.t_end:.6g}")
        return simulation.run(sim, scene, writer, progress=progress, checkpoint=checkpoint, resume=driver)


def ensure_run(scene: Scene, engine: str, out: str | Path, state: State | Callable[[], State] | None = None) -> str:
    """Make `out` a complete run of `scene`: reuse it if complete, resume it from its
    checkpoint if a run of the same scene was killed, else run it (from `state`, or the
    state a callable `state` returns, called only then; else the seeded initial state).
    Returns what was done: "skipped (complete)", "resumed" or "done". A run of the same
    scene and guards that stopped as untrustworthy is not made again (it would stop the
    same way): its `SimulationError` is raised from the file (delete the file to retry)."""
    if is_complete(out, scene):
        return "skipped (complete)"
    stopped = failure(out, scene)
    if stopped is not None:
        raise SimulationError(f"{Path(out).name}: {stopped} (made before; delete the file to run it again)")
    if resumable(out, scene, engine):  # a worker killed mid-run (or a stricter guard) left a checkpoint
        resume_file(out, scene=scene)
        return "resumed"
    run_to_file(scene, engine, out, state() if callable(state) else state, overwrite=True)
    return "done"


def extend_run(source: str | Path, out: str | Path, overrides: list[str]) -> str:
    """Make `out` the continuation of the finished run `source`: the same engine and scene
    but for `overrides` (``section.key=value``, e.g. a later ``run.t_end``), from the
    state at `source`'s last snapshot (`wetmd.initial.snapshot_state`). Reused when
    complete, resumed when killed (`ensure_run`). Returns what `ensure_run` did.

    The continuation restarts the engine from the snapshot, so it is the same physics, not
    the same steps as one run to the later end (the MD's neighbour lists, and its adaptive
    stiffness level, are set anew from the snapshot).
    """
    from .initial import snapshot_state

    with RunFile(source) as run:
        if run.metadata.get("status") != "complete":
            raise ValueError(f"{str(source)!r}: not a finished run (status {run.metadata.get('status')!r}); "
                             "resume it before extending it")
        scene = run.scene.with_overrides(overrides)
        engine = run.metadata["engine"]
    return ensure_run(scene, engine, out, lambda: snapshot_state(source, scene, engine, -1)[0])


def resumable(out: str | Path, scene: Scene, engine: str) -> bool:
    """True if `out` has a readable checkpoint of a run of `scene` (`covers`) with
    `engine` (the file itself interrupted, killed or stopped), so that `resume_file`
    continues it."""
    try:
        saved_scene, saved_engine, _, _ = read_checkpoint(checkpoint_path(out), arrays=False)
    except ValueError:
        return False
    return Path(out).exists() and saved_engine == engine and covers(saved_scene, scene, engine)


def is_complete(path: str | Path, scene: Scene | None = None) -> bool:
    """True if `path` is a readable run file whose status says it finished — and, given
    `scene`, was made with it (`covers`: the same keys the engine reads, guards no looser)
    and the same resolved model (`model_class`, which holds no guard: defaults can change
    between versions; an event-driven file from before its model was recorded counts as
    made with the scene's). A rerun reuses only such files."""
    return _status_of(path, scene) == "complete"


def failure(path: str | Path, scene: Scene) -> str | None:
    """The status ("failed: ...") of `path` where it is a run of `scene` (as `is_complete`
    reads it) that stopped as untrustworthy (`wetmd.errors.SimulationError`), else None."""
    status = _status_of(path, scene, same_guards=True)  # a stricter guard's stop says nothing of a looser one
    return status if status is not None and status.startswith("failed") else None


def _status_of(path: str | Path, scene: Scene | None, same_guards: bool = False) -> str | None:
    """The status of the run file `path` if it was made with `scene` (any run file if None;
    with `same_guards` the MD's guards too must be the scene's), else None."""
    try:
        with RunFile(path) as run:
            status = run.metadata.get("status")
            if scene is None:
                return status
            engine = run.metadata.get("engine")
            if engine not in ENGINES or not covers(run.scene, scene, engine):
                return None
            model = model_class(engine)
            made = model.from_metadata(run.metadata)
            if made is None:
                return status if engine == "ed" else None
            wanted = model.of(scene)
            same = made == wanted and (not same_guards or Guards.of(run.scene, engine) == Guards.of(scene, engine))
            return status if same else None
    except ValueError:
        return None


def model_class(engine: str):
    """The class that resolves a scene into the parameters `engine` runs with."""
    if engine == "md":
        from .md.model import MDModel

        return MDModel
    from .ed.model import EDModel

    return EDModel
