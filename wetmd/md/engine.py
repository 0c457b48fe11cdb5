"""The Warp MD engine: the `wetmd.simulation.Engine` facade over the device layer.

Where each part lives: the resolved parameters in `wetmd.md.model` (`MDModel`); the device
arrays in `wetmd.md.device_state` (`MDState`); the step, its recorded launches and the
captured graph in `wetmd.md.stepper` (`Stepper`); the neighbour list in
`wetmd.md.neighbors` and the bridge table in `wetmd.md.bridges`; the Warp kernels one
module per concept under `wetmd.kernels`, composed per feature set by `wetmd.kernels.md`,
with the bridge laws one module each in `wetmd.kernels.bridge_laws`. This module owns
the clock, the adaptive core's rule and the read-outs.

Two ways to run, bit for bit the same trajectory: eager steps and, with ``graph=True``
(the default), blocks of `GRAPH_STEPS` steps captured once as a Warp graph, after
`EAGER_STEPS` eager steps. The reorder of the particles by cell (at list rebuilds) keeps
neighbours close in memory; its order is canonical (by cell, ties by particle id) and it
runs at every `synchronize`, so a restored run continues bit for bit. ``ids[slot]``
names the particle in each slot; every read-out is in particle order.

The adaptive core's rule runs every `ADAPT_STEPS` steps on the engine's clock; the graph
blocks end on its ticks. Observables are gathered only at sample times. Error flags
(`wetmd.kernels.flags`) are checked at every sample and raise `SimulationError` with the
fix.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ..box import Box
from ..errors import SimulationError
from ..records import from_flat, to_flat
from ..scene import Scene
from ..state import State
from ..units import MASS
from .bridges import BridgeTable
from .device_state import MDState
from .model import MDModel
from .neighbors import NeighborList
from .stepper import GRAPH_STEPS, Stepper
from .warp_runtime import device, init_warp

EAGER_STEPS = 8 * GRAPH_STEPS
"""Steps an engine takes eagerly after its launches are recorded (at its start and at each
change of the core's level) before it captures a graph: a capture costs about a
millisecond per launch on the CPU, more than a short run gains from it."""
ADAPT_STEPS = 1024
"""Steps between two looks of the adaptive core's rule (`MDEngine._adapt`): the engine's own
clock, counted from its start, so that the trajectory does not depend on the sampling."""


@dataclass
class MDClock:
    """The MD engine's clock and ledger, saved and restored whole (its fields are the
    checkpoint's scalars). `t_start` is the time at step `steps_base` (the last change of
    dt), `steps_taken` this engine's steps, `step_offset` those of the state it began
    from, `ruptures` and `dissipated_before` [dE] what its device counters add to."""

    t_start: float
    steps_taken: int
    steps_base: int
    step_offset: int
    level: int
    rebuilds: int
    ruptures: int
    dissipated_before: float
    wall_time: float

    @classmethod
    def from_saved(cls, saved: dict) -> "MDClock":
        """The clock of a checkpoint's scalars (older checkpoints lack `steps_base`, `level`)."""
        return from_flat(cls, saved, defaults={"steps_base": 0, "level": 0})


class MDEngine:
    """Soft-sphere MD with hysteretic capillary bridges, on Warp's CPU or CUDA device.

    Args:
        scene: validated parameters; `md.*` keys choose the force laws, precision,
            time step, skin, table capacities and device.
        state: initial state; its bridges are loaded into the bridge table.
        graph: run blocks of steps as captured graphs (`advance_to`), else every step eagerly.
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
        wp = init_warp()
        from ..kernels.md import build_kernels, fill_params

        self.wp, self.scene, self.use_graph = wp, scene, graph
        self.box = Box.of(scene)
        self.base_model = MDModel.of(scene)
        if clock is not None:
            level = clock.level
        self.model = self.base_model.at_level(self.base_model.start_level(state) if level is None else level)
        self.kernels = build_kernels(self.model.features)
        self.params = fill_params(self.model)
        self.device = device(wp, self.model.device)
        restored = clock is not None
        if not restored:  # a new run from `state`
            clock = MDClock(t_start=state.time, steps_taken=0, steps_base=0, step_offset=state.step,
                            level=self.model.level, rebuilds=0, ruptures=state.ruptures,
                            dissipated_before=state.dissipated - state.ruptures * scene.rupture_energy,
                            wall_time=0.0)
        self._clock = clock  # its level, rebuilds and ruptures are read live by `clock`
        self.bridge_table = BridgeTable(wp, self.kernels, self.device, self.params, state.n_particles,
                                        self.model.max_bridges, self.model.wet, self.model.half_list,
                                        self.model.precision)
        self.bridge_table.load(state.bridges, latches)
        self.data = MDState(wp, self.model, self.kernels, self.device, self.box, state,
                            self.bridge_table.slots.bridges_now)
        self.neighbor_list = NeighborList(wp, self.kernels, self.model, self.device, self.params,
                                          self.data.particles, self.bridge_table, self.data.flags)
        self.stepper = Stepper(wp, self.kernels, self.device, self.params, self.data, self.neighbor_list,
                               self.bridge_table)
        self.stepper.record(self.dt, self.steps_taken)
        self.stepper.rebuild(forced=True, collect=False)  # the table holds the initial bridges
        if restored:
            self.neighbor_list.rebuilds = clock.rebuilds  # its count, the start-up rebuild not counted
        self.stepper.read_out_forces()

    @property
    def n(self) -> int:
        return self.data.n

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
        return self.neighbor_list.n_active

    def step_once(self) -> None:
        """One eager velocity-Verlet step of length dt (`wetmd.md.stepper.Stepper.step_once`)."""
        self.stepper.step_once()
        self._clock.steps_taken += 1

    def profile(self, enabled: bool = True) -> dict | None:
        """Start (or stop) timing the phases of the eager steps; the seconds per phase so far."""
        return self.stepper.profile(enabled)

    def advance_to(self, t: float) -> None:
        """Step until the step nearest to time `t` [time], looking at the adaptive rule every
        `ADAPT_STEPS` steps on the way; then check the error flags."""
        start = time.perf_counter()
        clock, stepper = self._clock, self.stepper
        while (target := clock.steps_base + round((t - clock.t_start) / self.dt)) > clock.steps_taken:
            tick = (clock.steps_taken // ADAPT_STEPS + 1) * ADAPT_STEPS
            stop = min(target, tick)
            blocks = self.use_graph and stepper.phase_time is None
            while blocks and clock.steps_taken < min(stop, stepper.recorded_at + EAGER_STEPS):
                self.step_once()
            # eager steps only to reach a multiple of GRAPH_STEPS (which divides ADAPT_STEPS), so
            # that the blocks end on the rule's ticks: the same steps either way, bit for bit
            while blocks and clock.steps_taken < stop and clock.steps_taken % GRAPH_STEPS:
                self.step_once()
            while blocks and stop - clock.steps_taken >= GRAPH_STEPS:
                stepper.step_block()
                clock.steps_taken += GRAPH_STEPS
            while clock.steps_taken < stop:
                self.step_once()
            if clock.steps_taken == tick:
                self._adapt()
        self.wp.synchronize_device(self.device)
        clock.wall_time += time.perf_counter() - start
        self._check()

    def _check(self) -> None:
        from ..kernels.md import flag_error

        where = f"at step {self.step} (t = {self.time:.6g}), or in the sample interval before it"
        message = flag_error(self.data.flags.numpy(), where, self.scene["md"], self.model.list_radius)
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
        v = self.data.particles.v.numpy().astype(np.float64)
        kinetic = 0.5 * MASS * float(np.einsum("ij,ij->", v, v))
        level = self.model.stiffness_level(2.0 * (kinetic + self._potential_energy()) / (3.0 * self.n))
        if level != self.model.level:
            self._clock.t_start, self._clock.steps_base = self.time, self.steps_taken
            self._set_level(level)

    def _set_level(self, level: int) -> None:
        """Softened `level` times (`MDModel.at_level`): new launch parameters and dt, the
        launches recorded again and the graph captured again at its next use."""
        from ..kernels.md import fill_params

        self.model = self.base_model.at_level(level)
        fill_params(self.model, into=self.params)  # the one value the list, the table and the launches hold
        self.stepper.record(self.dt, self.steps_taken)
        self.stepper.bound_speeds()  # they grow with dt

    def synchronize(self) -> None:
        """Rebuild the neighbour list and recompute the forces at the present positions.

        Forces and bridge decisions are unchanged (the force kernel is idempotent at
        fixed positions); only the neighbour order, and so the rounding of the force
        sums, is reset. The driver does this at every sample, so a run restored from
        any sample's checkpoint continues bit for bit on the same device and precision.
        """
        self.stepper.rebuild(forced=True)
        self.stepper.read_out_forces()

    def clock(self) -> MDClock:
        """The engine's clock and ledger now."""
        return replace(self._clock, level=self.model.level, rebuilds=self.rebuilds, ruptures=self.rupture_count())

    def checkpoint(self) -> dict:
        """Everything `restore` needs (call right after `synchronize`), in native precision:
        the particles' arrays, the bridges with their latches, and the `clock` whole."""
        bridges, latches = self._bridges()
        particles, by_id = self.data.particles, self.data.by_id
        return {
            "positions": by_id(particles.x), "velocities": by_id(particles.v), "images": by_id(particles.image),
            "bridges": bridges, "latches": latches, **to_flat(self.clock()),
        }

    @classmethod
    def restore(cls, scene: Scene, saved: dict) -> "MDEngine":
        """The engine as it was when `checkpoint` was taken, built whole from it."""
        state = State(saved["positions"], saved["velocities"], scene.box_length, saved["images"], saved["bridges"])
        return cls(scene, state, latches=saved.get("latches"), clock=MDClock.from_saved(saved))

    # ------------------------------------------------------------------ read-out
    @property
    def rebuilds(self) -> int:
        """Neighbour-list rebuilds so far (a device counter: read at samples)."""
        return self.neighbor_list.rebuilds

    @property
    def time(self) -> float:
        return self._clock.t_start + (self._clock.steps_taken - self._clock.steps_base) * self.dt

    @property
    def step(self) -> int:
        """Steps since the run's origin: those of the initial state plus this engine's."""
        return self._clock.step_offset + self._clock.steps_taken

    def state(self) -> State:
        """The current state as host arrays (float64), in particle order, positions in the
        box (the device wraps them only at list rebuilds: here the host does)."""
        pairs, _ = self._bridges()
        particles, by_id = self.data.particles, self.data.by_id
        positions, images = self.box.wrap(by_id(particles.x).astype(np.float64), by_id(particles.image))
        return State(
            positions, by_id(particles.v).astype(np.float64), self.box.length, images, pairs, self.time,
            self.step, self.rupture_count(), self.dissipated_energy(), self.model.stiffness,
        )

    def _bridges(self) -> tuple[np.ndarray, np.ndarray]:
        """(the bridged pairs in particle ids, their stiffness latches), collected from the
        list slots into the table now."""
        self.bridge_table.collect(self.neighbor_list.rows, self.data.flags)
        self._check()  # a table overflow is flagged where the table is written: at a rebuild, and here
        return self.bridge_table.pairs_and_latches(self.data.particles.ids.numpy())

    def rupture_count(self) -> int:
        return self._clock.ruptures + int(self.data.particles.ruptures.numpy().sum())

    def dissipated_energy(self) -> float:
        """E_diss = dE * ruptures [energy] (bridged potential at d_c, removed at rupture)."""
        return self.scene.rupture_energy * self.rupture_count() + self._clock.dissipated_before

    def observables(self) -> dict[str, float]:
        """Scalar observables now; ``max_overlap`` is the deepest core overlap [d] since the
        previous call (the call starts a new interval)."""
        overlap = self.data.particles.overlap
        v = self.data.by_id(self.data.particles.v).astype(np.float64)
        worst = float(overlap.numpy().max())
        overlap.zero_()  # the maximum is per sample interval
        return {
            "kinetic_energy": 0.5 * MASS * float(np.einsum("ij,ij->", v, v)),
            "potential_energy": self._potential_energy(),
            "dissipated_energy": self.dissipated_energy(),
            "bridge_count": self.bridge_table.bridge_count(),
            "rupture_count": self.rupture_count(),
            "max_overlap": worst,
            "neighbor_rebuilds": self.rebuilds,
            "stiffness": self.model.stiffness,
            "time_step": self.dt,
        }

    def event_tally(self, clear: bool = False) -> dict[str, int]:
        """The well law's events at d_c since the engine began (or the last `clear`): events
        applied, rounds that applied one, steps with candidates, closure passes, candidates
        listed (`wetmd.kernels.well_events`; all 0 for the other laws). A host read."""
        from ..kernels.well_events import (
            CANDIDATES,
            EMPTY_ROUNDS,
            EVENTS,
            PASSES,
            ROUNDS,
        )

        tally = self.data.well.tally
        counts = tally.numpy()  # the other laws' stub stays zero
        if clear:
            tally.zero_()
        return {"events": int(counts[EVENTS]), "rounds": int(counts[ROUNDS] - counts[EMPTY_ROUNDS]),
                "steps_with_candidates": int(counts[EMPTY_ROUNDS]), "closure_passes": int(counts[PASSES]),
                "candidates": int(counts[CANDIDATES])}

    def _potential_energy(self) -> float:
        """E_pot now [dE], summed in particle order (a host read). The steps compute
        forces only; the energy kernel runs here, at the positions of the last step's
        forces, which it leaves as they are (the force kernel is idempotent there)."""
        self.stepper.read_out_forces()
        return float(self.data.by_id(self.data.potential).astype(np.float64).sum())

    def metadata(self) -> dict:
        """The device and the scene's resolved model, field by field (`MDModel.metadata`; with
        the adaptive stiffness the stiffness and dt in force are observables, per sample)."""
        return {"device": str(self.device), **self.base_model.metadata()}
