"""The run loop shared by both engines: sample, check, write, checkpoint, show progress.

An engine implements `Engine` (both `wetmd.md.MDEngine` and
`wetmd.ed.EventDrivenEngine` do); this module does the rest, in this order at every
sample time t
(``scene.sample_times(start)``: a run that continues a state at t > 0 starts its
samples there):

1. ``engine.advance_to(t)``;
2. observables, plus ``temperature`` = 2 E_kin / (3 N), ``energy_error`` =
   (E - E_0) / E_0 with E = E_kin + E_pot + E_diss and E_0 the first sample's E, and
   ``energy_drift`` = (E - E_ref) / <E_kin>: the change of the balance over the last
   `DRIFT_WINDOW` t0 (since the latest sample at or before t - window; the first sample
   while the run is younger) against the mean kinetic energy of the samples in that
   window (a bound pair's kinetic energy vanishes where it turns; the window's mean
   does not, while it still falls with the gas's temperature). After t0 the gas keeps
   a fraction of a per cent of E_0 as kinetic energy, so ``energy_error`` would not see
   clusters heat up; ``energy_drift`` does, and does not carry the integration error
   of the early, fast collisions (which stays in ``energy_error``);
3. the row written (and flushed), and a snapshot where t is a snapshot time;
4. the run stopped with `SimulationError` where a guard trips (`wetmd.guards.Guards`:
   ``energy_error``, ``energy_drift``, the MD's core overlap, a value not finite), with
   the engine's ``guard_advice``; the file stays readable;
5. ``engine.synchronize()`` (the MD's adaptive core runs on the engine's own clock, not
   here), so that every sample is a point the run can be restored to bit for bit; a
   checkpoint every ``run.checkpoint_every`` samples and when SIGINT or SIGTERM asked the
   run to stop (it then stops with `Interrupted`). A run that completes removes its
   checkpoint: only unfinished runs keep one.
"""

from __future__ import annotations

import collections
import math
import signal
import threading
import time as wallclock
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import Interrupted, SimulationError
from .guards import Guards
from .io.checkpoint import write_checkpoint
from .io.h5md import H5MDWriter
from .progress import ProgressBar
from .scene import Scene
from .state import State

DRIFT_WINDOW = 0.25
"""Window of the ``energy_drift`` check [t0] (a dry scene: [t_end])."""


@runtime_checkable
class Engine(Protocol):
    """The contract of an engine with the run loop. Times in tau, energies in dE."""

    name: str
    """"md" or "ed": the scene section the engine reads (`wetmd.scene.ENGINES`)."""
    guard_advice: str
    """What to change when a guard trips, in the engine's own keys (e.g. "lower md.dt")."""
    wall_time: float
    """Seconds of wall time spent advancing, over the run's whole life (resumes included)."""

    @property
    def time(self) -> float:
        """The simulated time now."""

    @property
    def step(self) -> int:
        """Steps (MD) or events (event-driven) since the run's origin."""

    def advance_to(self, t: float) -> None:
        """Advance to time `t` (the MD: to the step nearest it)."""

    def observables(self) -> dict[str, float]:
        """kinetic_energy, potential_energy, dissipated_energy, bridge_count, rupture_count, ..."""

    def rupture_count(self) -> int:
        """Bridges ruptured since the run's origin."""

    def dissipated_energy(self) -> float:
        """Energy dissipated since the run's origin [dE]."""

    def state(self) -> State:
        """The state now, in particle order."""

    def synchronize(self) -> None:
        """Make the present a point the run can be restored to bit for bit."""

    def checkpoint(self) -> dict:
        """Everything `restore` needs: arrays and the engine's clock, whole."""

    @classmethod
    def restore(cls, scene: Scene, saved: dict) -> "Engine":
        """The engine as it was at `checkpoint`."""

    def metadata(self) -> dict:
        """What the run file records of the engine (device, resolved model)."""


@dataclass
class Summary:
    """What a finished run reports: final T over T0, counters, energy balance, wall time.

    `steps` counts this run's own steps (MD) or events (event-driven) from `start_time`,
    not those of a run it continues."""

    engine: str
    start_time: float
    time: float
    temperature_ratio: float
    ruptures: int
    bridges: int
    energy_error: float
    energy_drift: float
    wall_time: float
    steps: int
    drift_window: float
    """The span [tau] the energy drift was taken over: `DRIFT_WINDOW` t0, or the run's own length if shorter."""
    scene: Scene
    """The run's scene: its T0 in dE (`Scene.temperature_in_dE`), t0 and `Scene.regime_note`."""

    def lines(self) -> list[str]:
        run = f"t = {self.start_time:.6g} to {self.time:.6g} tau" if self.start_time else f"t = {self.time:.6g} tau"
        t0, note = self.scene.t0, self.scene.regime_note()
        span = f"{self.drift_window / t0:.3g} t0" if math.isfinite(t0) else f"{self.drift_window:.3g} tau"
        return [
            f"engine {self.engine}: {run}, {self.steps} {'events' if self.engine == 'ed' else 'steps'} "
            f"in {self.wall_time:.1f} s of wall time",
            f"T / T0 = {self.temperature_ratio:.6g} ({self.scene.temperature_in_dE()})",
            f"bridge ruptures since t = 0: {self.ruptures}; bridges now: {self.bridges}",
            f"energy balance (E_kin + E_pot + E_diss - E_0) / E_0 = {self.energy_error:.3g}",
            f"energy drift over the last {span} / mean E_kin there = {self.energy_drift:.3g}",
        ] + ([f"note: {note}"] if note else [])


class _StopRequest:
    """SIGINT / SIGTERM set `requested`; a second signal interrupts at once."""

    def __init__(self):
        self.requested = False
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def run(engine: Engine, scene: Scene, writer: H5MDWriter, progress: bool = True, checkpoint=None,
        resume: dict | None = None, guards: Guards | None = None) -> Summary:
    """Advance `engine` to the scene's end, writing every sample and snapshot.

    Args:
        checkpoint: path of the checkpoint file, or None for no checkpoints.
        resume: the driver record of a checkpoint (``next_sample``, ``e0``) to continue from.
        guards: the checks of every sample; by default the scene's for the engine (`Guards.of`).
    """
    guards = guards if guards is not None else Guards.of(scene, engine.name)
    window_name = f"{DRIFT_WINDOW} t0" if math.isfinite(scene.t0) else f"{DRIFT_WINDOW} t_end"
    start_time = float(resume.get("start_time", 0.0)) if resume else engine.time
    start_step = int(resume.get("start_step", 0)) if resume else engine.step
    window = DRIFT_WINDOW * (scene.t0 if math.isfinite(scene.t0) else scene.t_end)
    history = collections.deque(zip(resume.get("drift_times", []), resume.get("drift_totals", []),
                                    resume.get("drift_kinetic", []))) if resume else collections.deque()
    times = scene.sample_times(start_time)
    snapshots = set(scene.snapshot_times(start_time))
    every = scene["run"]["checkpoint_every"]
    first = int(resume["next_sample"]) if resume else 0
    e0 = float(resume["e0"]) if resume else None
    n = scene.n_particles
    bar = ProgressBar(scene.t_end, engine.time, progress)
    start = wallclock.perf_counter()
    obs = {key[len("last_"):]: v for key, v in resume.items() if key.startswith("last_")} if resume else {}
    try:
        with _StopRequest() as stop:
            for k in range(first, len(times)):
                engine.advance_to(times[k])
                obs = dict(engine.observables())
                total = obs["kinetic_energy"] + obs["potential_energy"] + obs["dissipated_energy"]
                if e0 is None:
                    e0 = total
                obs["temperature"] = 2.0 * obs["kinetic_energy"] / (3.0 * n)
                obs["energy_error"] = (total - e0) / e0 if e0 else 0.0
                history.append((engine.time, total, obs["kinetic_energy"]))
                while len(history) > 1 and history[1][0] <= engine.time - window:
                    history.popleft()
                obs["energy_drift"] = drift_of(history)
                writer.write_sample(engine.step, engine.time, obs)
                if times[k] in snapshots:
                    writer.write_snapshot(engine.state())
                guards.check(obs, engine, window_name)
                engine.synchronize()
                last = k == len(times) - 1
                if checkpoint is not None and not last and (stop.requested or (every and k % every == 0)):
                    driver = {"next_sample": k + 1, "e0": e0, "step": engine.step, "start_time": start_time,
                              "start_step": start_step,
                              "drift_times": np.array([t for t, _, _ in history]),
                              "drift_totals": np.array([e for _, e, _ in history]),
                              "drift_kinetic": np.array([k for _, _, k in history])}
                    driver.update({f"last_{key}": value for key, value in obs.items()})
                    write_checkpoint(checkpoint, scene, engine.name, engine.checkpoint(), driver)
                bar.update(engine.time, f"T/T0={obs['temperature'] / scene['system']['temperature']:.4f}", final=last)
                if stop.requested and not last:
                    writer.set_metadata(status=f"interrupted at t = {engine.time:.6g}")
                    raise Interrupted(
                        f"interrupted at t = {engine.time:.6g}; checkpoint written, continue with "
                        f"wetmd run --resume {writer.path}"
                    )
    except SimulationError as err:
        writer.set_metadata(status=f"failed: {err}", failed_at=engine.time, wall_time=wallclock.perf_counter() - start)
        raise
    finally:
        bar.close()
    writer.set_metadata(status="complete", wall_time=engine.wall_time, **engine.metadata())
    if checkpoint is not None:  # a complete run needs none: --resume and reruns read the run file
        Path(checkpoint).unlink(missing_ok=True)
    return Summary(
        engine=engine.name, start_time=start_time, time=engine.time,
        temperature_ratio=obs["temperature"] / scene["system"]["temperature"], ruptures=int(obs["rupture_count"]),
        bridges=int(obs["bridge_count"]), energy_error=obs["energy_error"], energy_drift=obs["energy_drift"],
        wall_time=engine.wall_time, steps=engine.step - start_step, drift_window=history[-1][0] - history[0][0],
        scene=scene,
    )


def drift_of(window) -> float:
    """``energy_drift`` of a window of samples, each (time, E_kin + E_pot + E_diss, E_kin):
    the change of the balance from the first to the last, over the window's mean kinetic
    energy (0 where that is 0: a gas at rest)."""
    kinetic = sum(k for _, _, k in window) / len(window)
    return (window[-1][1] - window[0][1]) / kinetic if kinetic > 0 else 0.0
