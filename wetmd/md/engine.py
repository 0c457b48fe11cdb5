"""The Warp MD engine: the `wetmd.simulation.Engine` facade over its `DeviceLayer`
(`wetmd.md.device_layer`: the arrays, neighbour list, bridge table and step).

This module owns the clock (`MDClock`), the adaptive core's rule, which looks every
`ADAPT_STEPS` steps of the engine's own clock (the trajectory does not depend on the
sampling), and the read-outs, in particle order. The error flags (`wetmd.kernels.flags`)
are read after every `advance_to` and raise `SimulationError` with the fix.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..box import Box
from ..errors import SimulationError
from ..records import to_flat
from ..scene import Scene
from ..state import State
from .clock import MDClock
from .device_layer import DeviceLayer
from .model import MDModel
from .warp_runtime import init_warp

ADAPT_STEPS = 1024
"""Steps between two looks of the adaptive core's rule (`MDEngine._adapt`); a multiple of
`wetmd.md.stepper.GRAPH_STEPS`, so that the graph blocks end on its ticks."""


class MDEngine:
    """Soft-sphere MD with hysteretic capillary bridges, on Warp's CPU or CUDA device.

    Attributes: ``scene``, ``box`` and ``model``, the `MDModel` in force (the adaptive
    core's level sets its stiffness and dt); the device side is private (`DeviceLayer`).

    Args:
        scene: validated parameters; `md.*` keys choose the force laws, precision,
            time step, skin, table capacities and device.
        state: initial state; its bridges are loaded into the bridge table.
        graph: run blocks of steps as captured graphs (`advance_to`), else every step
            eagerly: bit for bit the same trajectory.
        level: the adaptive core's level to start at (`MDModel.at_level`); by default the
            level of the state's core stiffness where it records one (a continuation keeps
            its source's core), else the rule's at the state's temperature.
        latches: the stiffness latch of each of the state's bridges (a checkpoint's), else none.
        clock: the clock and ledger to continue (a checkpoint's: `restore`), else a new one
            from the state's time and counters.
    """

    name = "md"
    guard_advice = "lower md.dt or raise md.stiffness"
    """What a tripped guard tells the user (`wetmd.simulation.Engine`)."""

    def __init__(self, scene: Scene, state: State, graph: bool = True, level: int | None = None,
                 latches=None, clock: MDClock | None = None):
        self.scene, self.box, self._use_graph = scene, Box.of(scene), graph
        self._base_model = MDModel.of(scene)
        if clock is not None:
            level = clock.level
        self.model = self._base_model.at_level(self._base_model.start_level(state) if level is None else level)
        self._clock = clock or MDClock.starting_from(state, self.model.level, scene.rupture_energy)
        self._layer = DeviceLayer(init_warp(), self.model, self.box, state, latches)
        self._layer.start(self.dt, self.steps_taken, clock.rebuilds if clock is not None else None)

    @property
    def n(self) -> int:
        """The number of particles."""
        return self._layer.arrays.n

    @property
    def dt(self) -> float:
        """The time step in force [tau] (the adaptive core's level sets it)."""
        return self.model.dt

    @property
    def steps_taken(self) -> int:
        """Steps taken by this engine (`step` adds those of its initial state)."""
        return self._clock.steps_taken

    @property
    def wall_time(self) -> float:
        """Seconds spent advancing, over the run's whole life (resumes included)."""
        return self._clock.wall_time

    @property
    def n_active(self) -> int:
        """Particles with a non-empty neighbour list since the last rebuild (a host read)."""
        return self._layer.neighbors.n_active

    def step_once(self) -> None:
        """One eager velocity-Verlet step of length dt (`wetmd.md.stepper.Stepper.step_once`)."""
        self._layer.stepper.step_once()
        self._clock.steps_taken += 1

    def profile(self, enabled: bool = True) -> dict | None:
        """Start (or stop) timing the phases of the eager steps; the seconds per phase so far."""
        return self._layer.stepper.profile(enabled)

    def advance_to(self, t: float) -> None:
        """Step until the step nearest to time `t` [time], looking at the adaptive rule every
        `ADAPT_STEPS` steps on the way; then check the error flags."""
        start = time.perf_counter()
        clock = self._clock
        while (target := clock.steps_base + round((t - clock.t_start) / self.dt)) > clock.steps_taken:
            tick = (clock.steps_taken // ADAPT_STEPS + 1) * ADAPT_STEPS
            stop = min(target, tick)
            self._layer.stepper.take(clock.steps_taken, stop, self._use_graph)
            clock.steps_taken = stop
            if stop == tick:
                self._adapt()
        self._layer.wait()
        clock.wall_time += time.perf_counter() - start
        self._check()

    def wait(self) -> None:
        """Wait until the device has done the work launched so far (a CUDA launch returns at once)."""
        self._layer.wait()

    def _check(self) -> None:
        from ..kernels.md import flag_error

        where = f"at step {self.step} (t = {self.time:.6g}), or in the sample interval before it"
        message = flag_error(self._layer.flags(), where, self.scene["md"], self.model.list_radius)
        if message:
            raise SimulationError(message)

    def _adapt(self) -> None:
        """The adaptive core's rule, on the engine's clock (`ADAPT_STEPS`): the level
        `MDModel.stiffness_level` asks for at the temperature the gas would have with its
        potential energy returned to motion, 2 (E_kin + E_pot) / 3N (collisions in progress
        hold kinetic energy in the cores). A change acts on contacts that begin after it:
        each contact keeps the stiffness it began with (`wetmd.kernels.forces`), so no
        collision gains or loses energy by it and nothing is booked."""
        if not self.model.adaptive_stiffness or not self.model.wet:
            return
        kinetic = self._layer.arrays.kinetic_energy(in_particle_order=False)
        level = self.model.stiffness_level(2.0 * (kinetic + self._layer.potential_energy()) / (3.0 * self.n))
        if level != self.model.level:
            self._clock.t_start, self._clock.steps_base = self.time, self.steps_taken
            self._set_level(level)

    def _set_level(self, level: int) -> None:
        """Softened `level` times (`MDModel.at_level`): the new model's launch parameters and dt."""
        self.model = self._base_model.at_level(level)
        self._layer.set_model(self.model, self.steps_taken)

    def synchronize(self) -> None:
        """Rebuild the neighbour list and recompute the forces at the present positions.

        Forces and bridge decisions are unchanged (the force kernel is idempotent at
        fixed positions); only the neighbour order, and so the rounding of the force
        sums, is reset. The driver does this at every sample, so a run restored from
        any sample's checkpoint continues bit for bit on the same device and precision.
        """
        self._layer.refresh()

    def clock(self) -> MDClock:
        """The engine's clock and ledger now."""
        return replace(self._clock, level=self.model.level, rebuilds=self.rebuilds, ruptures=self.rupture_count())

    def checkpoint(self) -> dict:
        """Everything `restore` needs (call right after `synchronize`), in native precision:
        the particles' arrays, the bridges with their latches, and the `clock` whole."""
        bridges, latches = self._bridges()
        positions, velocities, images = self._layer.particles()
        return {"positions": positions, "velocities": velocities, "images": images, "bridges": bridges,
                "latches": latches, **to_flat(self.clock())}

    @classmethod
    def restore(cls, scene: Scene, saved: dict) -> "MDEngine":
        """The engine as it was when `checkpoint` was taken, built whole from it."""
        state = State(saved["positions"], saved["velocities"], scene.box_length, saved["images"], saved["bridges"])
        return cls(scene, state, latches=saved.get("latches"), clock=MDClock.from_saved(saved))

    # ------------------------------------------------------------------ read-out
    @property
    def rebuilds(self) -> int:
        """Neighbour-list rebuilds so far (a device counter: read at samples)."""
        return self._layer.neighbors.rebuilds

    @property
    def time(self) -> float:
        """The time now [time]."""
        return self._clock.time(self.dt)

    @property
    def step(self) -> int:
        """Steps since the run's origin: those of the initial state plus this engine's."""
        return self._clock.step_offset + self._clock.steps_taken

    def state(self) -> State:
        """The current state as host arrays (float64), in particle order, positions in the
        box (the device wraps them only at list rebuilds: here the host does)."""
        pairs, _ = self._bridges()
        positions, velocities, images = self._layer.particles()
        positions, images = self.box.wrap(positions.astype(np.float64), images)
        return State(positions, velocities.astype(np.float64), self.box.length, images, pairs, self.time, self.step,
                     self.rupture_count(), self.dissipated_energy(), self.model.stiffness)

    def _bridges(self) -> tuple[np.ndarray, np.ndarray]:
        """(the bridged pairs in particle ids, their stiffness latches), collected from the
        list slots into the table now."""
        pairs = self._layer.bridges()
        self._check()  # a table overflow is flagged where the table is written: at a rebuild, and here
        return pairs

    def rupture_count(self) -> int:
        """Bridges ruptured since the run's origin."""
        return self._clock.ruptures + self._layer.ruptures()

    def dissipated_energy(self) -> float:
        """E_diss = dE * ruptures [energy] (bridged potential at d_c, removed at rupture)."""
        return self.scene.rupture_energy * self.rupture_count() + self._clock.dissipated_before

    def observables(self) -> dict[str, float]:
        """Scalar observables now; ``max_overlap`` is the deepest core overlap [d] since the
        previous call (the call starts a new interval)."""
        worst = self._layer.take_max_overlap()
        return {
            "kinetic_energy": self._layer.arrays.kinetic_energy(),
            "potential_energy": self._layer.potential_energy(),
            "dissipated_energy": self.dissipated_energy(),
            "bridge_count": self._layer.table.bridge_count(),
            "rupture_count": self.rupture_count(),
            "max_overlap": worst,
            "neighbor_rebuilds": self.rebuilds,
            "stiffness": self.model.stiffness,
            "time_step": self.dt,
        }

    def event_tally(self, clear: bool = False) -> dict[str, int]:
        """The well law's events at d_c since the start, or the last `clear` (`MDState.event_tally`)."""
        return self._layer.arrays.event_tally(clear)

    def forces(self) -> np.ndarray:
        """The force on each particle from the last force evaluation [dE / d], in particle order."""
        return self._layer.arrays.by_id(self._layer.arrays.particles.f)

    def metadata(self) -> dict:
        """The device and the scene's resolved model, field by field (`MDModel.metadata`; with
        the adaptive stiffness the stiffness and dt in force are observables, per sample)."""
        return {"device": str(self._layer.device), **self._base_model.metadata()}
