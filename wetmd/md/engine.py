"""Host side of the Warp MD engine: device arrays, neighbour list, time loop.

Where each concept lives: the resolved parameters in `wetmd.md.model` (`MDModel`),
the force laws one module each in `wetmd.kernels.bridge_laws`, the Warp kernels one module
per concept under `wetmd.kernels` (launch parameters, minimum image, force laws and the
force kernel, integrator, neighbour list and reorder), composed per feature set by
`wetmd.kernels.md`. Host side, each beside the kernels it launches: the neighbour list
(`wetmd.md.neighbors.NeighborList`: grid, list, active particles, rebuild plan,
reorder) and the bridge table (`wetmd.md.bridges.BridgeTable`); this module owns the
particles' device arrays, launches the integrator and the force kernel, and composes
the steps.

One velocity-Verlet step, in this order:

1. ``kick_drift``: v += F dt/2m, x += v dt, elastic walls; sets the device flag
   ``rebuild`` if a particle moved more than half the skin since the last build. With
   the well law its events at d_c first (`wetmd.kernels.well_events`: the candidates,
   closed under what events can do, then rounds of each group's earliest event, from the
   velocities the kick will give, in time order); ``kick_drift`` then moves the particles
   no candidate pair holds and ``drift_joined`` the others (the kick and the flight the
   event-driven engine makes). In a wet gas whose law has no force
   jumps, ``settle_exits`` then lists the contacts the drift ended, with their missed work;
2. if that flag is set: `plan_rebuild` counts the rebuild and decides the reorder (every
   tenth rebuild, and at every `synchronize`: ``md.spatial_sort``), the bridges go from
   the list slots into the bridge table, the particles are reordered, and the hash grid
   and the Verlet list are rebuilt, with the list of the particles that have neighbours
   (the only ones step 3 works on), each slot taking its bridge state from the table;
   ``clear_idle`` then zeroes force and energy of the particles left without neighbours;
3. ``forces``: forces, bridge formation and rupture from the new positions (the
   bridge state of each list slot updated in place), the contacts that began and the
   crossings of a force jump, with their missed work; the potential energy only where
   it is read (``forces_and_energy``, at samples);
4. with the well law ``clear_shifts`` (the events' position shifts, read by step 3); in a
   wet gas ``apply_jumps`` (the step's missed work, `wetmd.kernels.forces.payment_kernels`),
   then ``kick``: v += F dt/2m and the payments (with the well law also the next drift's
   speed bounds).

Two ways to run it, bit for bit the same trajectory: **eager** (`step_once`: recorded
launches and one host read of the rebuild flag per step) and **device-resident**
(`advance_to` with ``graph=True``, the default, after `EAGER_STEPS` eager steps: blocks of `GRAPH_STEPS` steps captured
once as a Warp graph, the rebuild under ``wp.capture_if``, no host read until the
sample). The force kernel reads the count of particles with neighbours on the device
(a grid-stride loop), so neither path reads it on the host. A host read per step would
set the speed on CUDA; on the CPU the graph is faster too (validation/md_throughput).

The reorder keeps neighbours close in memory (the cost per particle-step would
otherwise grow with N as the gas mixes); the order is canonical — by cell, ties by
particle id — and the reorder count restarts at every synchronisation, so a restored
run continues bit for bit. ``ids[slot]`` names the particle in each slot; every read-out is in particle
order.

The adaptive core's rule runs every `ADAPT_STEPS` steps on the engine's clock; the
graph blocks end on its ticks. Observables are gathered only at sample times. Error
flags (`wetmd.kernels.flags`) are checked at every sample and raise `SimulationError`
with the fix.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..box import Box
from ..errors import SimulationError
from ..records import from_flat, to_flat
from ..scene import Scene
from ..state import State
from ..units import DIAMETER, MASS
from .bridges import BridgeTable
from .model import MDModel
from .neighbors import NeighborList
from .warp_runtime import device, init_warp

PERMUTED = ("x", "v", "f", "image", "ruptures", "overlap", "ids", "shift")  # per-particle arrays a reorder moves
PAIRS_PER_PARTICLE = 6
"""Slots per particle of the lists of contacts and of pairs owed work: a sphere touches at
most 12 others."""
GRAPH_STEPS = 32
"""Steps per captured graph."""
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
        level: the adaptive core's level to start at (`MDModel.at_level`); by default the
            level of the state's core stiffness where it records one (a continuation keeps
            its source's core), else the rule's at the state's temperature.
        latches: the stiffness latch of each of the state's bridges (a checkpoint's), else none.
        clock: the clock and ledger to continue (a checkpoint's: `restore`), else a new one
            from the state's time and counters.
    """

    name = "md"

    def __init__(self, scene: Scene, state: State, graph: bool = True, level: int | None = None,
                 latches=None, clock: MDClock | None = None):
        wp = init_warp()
        from ..kernels.md import (
            FLAG_COUNT,
            build_kernels,
            fill_params,
            scalar_type,
            vector_type,
            well_struct,
        )

        self.wp = wp
        self.scene = scene
        md = scene["md"]
        self.box = Box.of(scene)
        self.base_model = MDModel.of(scene)
        if clock is not None:
            level = clock.level
        self.model = self.base_model.at_level(self.base_model.start_level(state) if level is None else level)
        self.kernels = build_kernels(self.model.features)
        self.params = fill_params(self.model)
        self.device = device(wp, md["device"])
        self.graph = graph
        self.n = state.n_particles
        self.dt = self.model.dt
        self.energy_tolerance = self.model.energy_tolerance
        self.drift_tolerance = self.model.drift_tolerance
        self.guard_advice = "lower md.dt or raise md.stiffness"  # what a tripped guard tells the user
        self.max_overlap = md["max_overlap"]
        self.rupture_energy = scene.rupture_energy
        restored = clock is not None
        if not restored:  # a new run from `state`
            clock = MDClock(t_start=state.time, steps_taken=0, steps_base=0, step_offset=state.step,
                            level=self.model.level, rebuilds=0, ruptures=state.ruptures,
                            dissipated_before=state.dissipated - state.ruptures * scene.rupture_energy,
                            wall_time=0.0)
        self.t_start = clock.t_start  # the time at steps_taken = steps_base: the last change of dt
        self.steps_taken = clock.steps_taken  # by this engine; `step` adds the initial state's count
        self.steps_base = clock.steps_base
        self.step_offset = clock.step_offset
        self.wall_time = clock.wall_time
        self._phase_time = None
        self.ruptures_before = clock.ruptures
        self.dissipated_before = clock.dissipated_before

        T = scalar_type(self.model.precision)
        self.np_dtype = np.float64 if md["precision"] == "float64" else np.float32
        V = vector_type(self.model.precision)
        dev = self.device
        positions, images = self.box.wrap(state.positions, state.images)
        self.x = wp.array(positions.astype(self.np_dtype), dtype=V, device=dev)
        self.v = wp.array(state.velocities.astype(self.np_dtype), dtype=V, device=dev)
        self.image = wp.array(images.astype(np.int32), dtype=wp.vec3i, device=dev)
        self.f = wp.zeros(self.n, dtype=V, device=dev)
        self.potential = wp.zeros(self.n, dtype=T, device=dev)
        self.overlap = wp.zeros(self.n, dtype=T, device=dev)
        self.ruptures = wp.zeros(self.n, dtype=wp.int64, device=dev)
        # a step's pair events: the well law's candidates at d_c (`wetmd.kernels.well_events`), and
        # the pairs owed missed work (force jumps, contacts begun and ended, the well's events
        # beside a core force: paid by `apply_jumps`); the contacts at the end of a step (the
        # laws without force jumps: looked at by `settle_exits` after the next drift). A
        # particle touches at most 12 others: 6 contacts per particle; a dry gas keeps one
        # slot of each, which its kernels take unread
        events = PAIRS_PER_PARTICLE * self.n if self.kernels.apply_jumps is not None else 1
        contacts = PAIRS_PER_PARTICLE * self.n if self.kernels.settle_exits is not None else 1
        self.event_i = wp.zeros(events, dtype=wp.int32, device=dev)
        self.event_j = wp.zeros(events, dtype=wp.int32, device=dev)
        self.event_de = wp.zeros(events, dtype=T, device=dev)
        self.event_dv = wp.zeros(events, dtype=V, device=dev)
        self.event_count = wp.zeros(1, dtype=wp.int32, device=dev)
        self.contact_i = wp.zeros(contacts, dtype=wp.int32, device=dev)
        self.contact_j = wp.zeros(contacts, dtype=wp.int32, device=dev)
        self.contact_r = wp.zeros(contacts, dtype=T, device=dev)
        self.contact_scale = wp.zeros(contacts, dtype=T, device=dev)
        self.contact_count = wp.zeros(1, dtype=wp.int32, device=dev)
        # what a step owes to the closing half kick (a dry gas owes nothing: one slot, unread)
        self.paid = wp.zeros(self.n if self.kernels.apply_jumps is not None else 1, dtype=V, device=dev)
        # the well law's shift of each particle in the step's drift (`wetmd.kernels.well_events`), read by
        # the force kernel and cleared after it (`clear_shifts`): a reorder between them moves it (zero for
        # the other laws)
        self.shift = wp.zeros(self.n, dtype=V, device=dev)
        self.ids = wp.array(np.arange(self.n, dtype=np.int32), dtype=wp.int32, device=dev)
        self.well_events = self._well_buffers(well_struct(self.model.precision), T, V)
        self.flags = wp.zeros(FLAG_COUNT, dtype=wp.int32, device=dev)
        self._force_threads = 1 if self.device.is_cpu else self.n
        self.bridge_table = BridgeTable(wp, self.kernels, dev, self.params, self.n, md["max_bridges"], self.model.wet,
                                        self.model.half_list)
        self.bridge_table.load(state.bridges, latches)
        particles = {name: getattr(self, name) for name in PERMUTED}
        self.neighbor_list = NeighborList(wp, self.kernels, self.model, dev, self.params, particles, self.bridge_table,
                                          self.flags)
        if self.kernels.rename_events is not None:  # a reorder between a step's events and their payment
            self.neighbor_list.on_reorder.append(lambda inverse: wp.launch(
                self.kernels.rename_events, self._force_threads,
                inputs=[inverse, self.event_i, self.event_j, self.event_count, self._force_threads], device=dev))
        self._graph = None
        self._record()
        self._rebuild_on_device(forced=True, collect=False)  # the table holds the initial bridges
        if restored:
            self.neighbor_list.rebuilds = clock.rebuilds  # its count, the start-up rebuild not counted
        self._forces()

    # ------------------------------------------------------------------ steps
    def _record(self) -> None:
        """Pack the arguments of the per-step launches once (packing costs more than a
        small kernel). The force kernel reads the active count on the device (a
        grid-stride loop): N threads on CUDA, one on the CPU, where threads run one after
        the other and each empty one would cost a call."""
        wp, k, nl, bt = self.wp, self.kernels, self.neighbor_list, self.bridge_table
        self._recorded_at = self.steps_taken

        def record(kernel, inputs, dim=self.n):
            return wp.launch(kernel, dim, inputs=inputs, device=self.device, record_cmd=True)

        w = self.well_events
        self._kick_drift = record(k.kick_drift, [self.x, self.v, self.f, nl.x_ref, self.dt, nl.rebuild_flag,
                                                 self.params, w.label])
        self._kick = record(k.kick, [self.v, self.f, self.paid, w.speed_bound, w.fastest, self.dt,
                                     self._force_threads], dim=self._force_threads)
        self._bound_launch = None if k.well_drift is None else record(
            k.well_drift.bound_speeds, [self.v, self.f, w.speed_bound, w.fastest, self.dt])
        force_inputs = [
            nl.active, nl.active_count, self.x, nl.neighbors, nl.neighbor_count, bt.bridged_slots, bt.bridges_now,
            nl.latches, self.f, self.potential, self.ruptures, self.overlap, self.params, self.v, self.event_i,
            self.event_j, self.event_de, self.event_dv, self.event_count, self.contact_i, self.contact_j,
            self.contact_r, self.contact_scale, self.contact_count, self.shift, self.well_events.far_sq, self.dt,
            self._force_threads,
        ]
        self._force_launch = record(k.forces, force_inputs, dim=self._force_threads)
        self._energy_launch = record(k.forces_and_energy, force_inputs, dim=self._force_threads)
        self._well_launches = None if k.well is None else self._record_well(record)
        threads = self._force_threads

        def then_cleared(count):
            """After a list's kernel on CUDA, the launch that clears its count (the CPU's one
            thread clears it itself)."""
            return [] if self.device.is_cpu else [record(k.clear_count, [count], dim=1)]

        self._jump_launches = [] if k.apply_jumps is None else [record(
            k.apply_jumps, [self.event_i, self.event_j, self.event_de, self.event_dv, self.event_count, self.x,
                            self.v, self.f, self.paid, self.dt, self.flags, self.params, threads], dim=threads),
            *then_cleared(self.event_count)]
        self._exit_launches = [] if k.settle_exits is None else [record(
            k.settle_exits, [self.contact_i, self.contact_j, self.contact_r, self.contact_scale, self.contact_count,
                             self.x, self.event_i, self.event_j, self.event_de, self.event_dv, self.event_count,
                             self.flags, self.params, threads], dim=threads),
            *then_cleared(self.contact_count)]
        nl.record_build()
        self._clear_idle = record(k.clear_idle, [nl.reach_count, self.f, self.potential])


    def _well_buffers(self, struct, T, V):
        """The well's event buffers (`wetmd.kernels.well_events.well_struct`): over the event
        list and per particle; one-slot stubs for the other laws, whose kick and drift take
        some of them unread."""
        from ..kernels.well_events import GROWING, LOOP_FLAGS, PENDING, TALLIES

        wp, dev = self.wp, self.device
        well = self.kernels.well is not None
        n = self.n if well else 1
        entries = len(self.event_i) if well else 1
        w = struct()
        w.pair_i, w.pair_j, w.de, w.dv, w.count = self.event_i, self.event_j, self.event_de, self.event_dv, \
            self.event_count
        w.start = wp.zeros(entries, dtype=V, device=dev)
        w.time = wp.zeros(entries, dtype=T, device=dev)
        w.bridged = wp.zeros(entries, dtype=wp.int32, device=dev)
        w.impulse = wp.zeros(n, dtype=V, device=dev)
        w.shift = self.shift
        w.clock = wp.zeros(n, dtype=T, device=dev)
        w.label = wp.full(n, -1, dtype=wp.int32, device=dev)
        for name in ("bound_prev", "bound_now", "energy", "best_time", "speed_bound", "far_sq"):
            setattr(w, name, wp.zeros(n, dtype=T, device=dev))
        w.fastest = wp.zeros(1, dtype=T, device=dev)
        w.best_tie = wp.zeros(n, dtype=wp.int64, device=dev)
        w.counted = wp.zeros(n, dtype=wp.int64, device=dev)
        w.epoch = wp.zeros(1, dtype=wp.int64, device=dev)
        w.best_code = wp.zeros(n, dtype=wp.int64, device=dev)
        w.ids = self.ids
        w.loops = wp.zeros(LOOP_FLAGS, dtype=wp.int32, device=dev)
        w.tally = wp.zeros(TALLIES, dtype=wp.int64, device=dev)
        self._growing, self._pending = w.loops[GROWING:GROWING + 1], w.loops[PENDING:PENDING + 1]
        return w

    def _record_well(self, record):
        """The well's recorded launches: (the candidates' listing, the closure pass, one round,
        the drift of the candidates' particles), each but the last a list in order; and
        ``_clear_shifts``."""
        from ..kernels.well_events import CHANGED, JOINS_PER_PASS, SCRATCH

        k, nl, bt, w, threads = self.kernels, self.neighbor_list, self.bridge_table, self.well_events, \
            self._force_threads
        rows = [nl.active, nl.active_count, self.x, nl.neighbors, bt.bridged_slots, w, self.dt, self.params, threads]
        on_list = [w, self.flags, threads]
        joins = [record(k.well.join_labels, [w, self.flags, CHANGED if last else SCRATCH, threads], dim=threads)
                 for last in [False] * (JOINS_PER_PASS - 1) + [True]]
        closure = joins + [record(kernel, rows if kernel is k.well.list_more else on_list, dim=threads)
                           for kernel in k.well.closure()]
        rounds = [record(k.well.reset_best, on_list, dim=threads),
                  record(k.well.crossing_times, [self.v, self.f, w, self.flags, self.dt, self.params, threads],
                         dim=threads),
                  record(k.well.break_ties, [self.x, w, self.flags, self.params, threads], dim=threads),
                  record(k.well.break_codes, [self.x, w, self.flags, self.params, threads], dim=threads),
                  record(k.well.apply_events, [self.x, self.v, self.f, w, nl.neighbors, bt.bridged_slots, nl.latches,
                                               self.ruptures, self.flags, self.dt, self.params, threads], dim=threads)]
        drift = record(k.well_drift.drift_joined, [self.x, self.v, self.f, w, nl.x_ref, self.dt, nl.rebuild_flag,
                                                   self.params, threads], dim=threads)
        self._clear_shifts = record(k.well_drift.clear_shifts, [w, threads], dim=threads)
        return [record(k.well.list_candidates, rows, dim=threads)], closure, rounds, drift

    def _rebuild_on_device(self, forced: bool = False, collect: bool = True) -> None:
        """The list rebuild (`NeighborList.rebuild_on_device`), then zero force and energy
        of the particles it left without neighbours (the force kernel visits the others)."""
        self.neighbor_list.rebuild_on_device(forced=forced, collect=collect)
        self._clear_idle.launch()

    def _rebuild(self, sort: bool = False) -> None:
        """Eager rebuild, reordering first if due, or if `sort`."""
        self._rebuild_on_device(forced=sort)

    @property
    def n_active(self) -> int:
        """Particles with a non-empty neighbour list since the last rebuild (a host read)."""
        return self.neighbor_list.n_active

    def _forces(self) -> None:
        """Forces at the present positions outside a step (at the start, a sample, a change of
        level): the read-out kernel, which takes the same decisions as the steps' kernel
        (the well law's events belong to a step's drift, not here) and lists the same
        contacts (a restored run finds its contacts as the run it continues left them)."""
        self.contact_count.zero_()
        self._energy_launch.launch()
        self._bound_speeds()

    def _bound_speeds(self) -> None:
        """The well law's speed bounds for the next drift, outside a step (the closing kick
        writes them in a step): after a read-out, a reorder or a change of dt."""
        if self._bound_launch is not None:
            self.well_events.fastest.zero_()
            self._bound_launch.launch()

    def _kick_and_drift(self) -> None:
        """The first half kick and the drift; with the well law its events at d_c between
        them (`wetmd.kernels.well_events`): the candidates, their closure and the rounds,
        each loop on the device (``wp.capture_while``; read on the host in eager steps)."""
        if self._well_launches is None:
            self._kick_drift.launch()
        else:
            listing, closure, rounds, drift = self._well_launches
            for launch in listing:
                launch.launch()
            self.wp.capture_while(self._growing, lambda: [launch.launch() for launch in closure])
            self.wp.capture_while(self._pending, lambda: [launch.launch() for launch in rounds])
            self._kick_drift.launch()  # the particles no candidate pair holds
            drift.launch()
        for launch in self._exit_launches:
            launch.launch()

    def step_once(self) -> None:
        """One eager velocity-Verlet step of length dt (one host read of the rebuild flag)."""
        mark = self._mark
        self._kick_and_drift()
        mark("integration")
        if self.neighbor_list.rebuild_flag.numpy()[0]:
            self._rebuild()
        mark("neighbours")
        self._force_launch.launch()
        mark("forces")
        self._close_step()
        mark("integration")
        self.steps_taken += 1

    def _close_step(self) -> None:
        """The closing half kick; in a wet gas, the missed work of the step's crossings owed
        before it (`wetmd.kernels.forces.payment_kernels`), which it pays."""
        if self._well_launches is not None:
            self._clear_shifts.launch()
        for launch in self._jump_launches:
            launch.launch()
        self._kick.launch()

    def _block(self):
        """The captured graph of GRAPH_STEPS steps (made at the first call)."""
        if self._graph is None:
            wp = self.wp
            wp.capture_begin(device=self.device, force_module_load=False)
            try:
                for _ in range(GRAPH_STEPS):
                    self._kick_and_drift()
                    wp.capture_if(self.neighbor_list.rebuild_flag, on_true=self._rebuild_on_device)
                    self._force_launch.launch()
                    self._close_step()
            finally:
                self._graph = wp.capture_end(device=self.device)
        return self._graph

    def step_block(self) -> None:
        """GRAPH_STEPS device-resident steps: one graph launch, no host read."""
        self.wp.capture_launch(self._block())
        self.steps_taken += GRAPH_STEPS

    def profile(self, enabled: bool = True) -> dict:
        """Start (or stop) timing the phases of `step_once`; returns the seconds per phase so far.

        Profiling synchronises the device after every phase, so use it for the split, not for
        the total rate.
        """
        self._phase_time = {"integration": 0.0, "neighbours": 0.0, "forces": 0.0} if enabled else None
        self._phase_start = time.perf_counter()
        return self._phase_time

    def _mark(self, phase: str) -> None:
        if self._phase_time is not None:
            self.wp.synchronize_device(self.device)
            now = time.perf_counter()
            self._phase_time[phase] += now - self._phase_start
            self._phase_start = now

    def advance_to(self, t: float) -> None:
        """Step until the step nearest to time `t` [time], looking at the adaptive rule every
        `ADAPT_STEPS` steps on the way; then check the error flags."""
        start = time.perf_counter()
        while (target := self.steps_base + round((t - self.t_start) / self.dt)) > self.steps_taken:
            tick = (self.steps_taken // ADAPT_STEPS + 1) * ADAPT_STEPS
            stop = min(target, tick)
            blocks = self.graph and self._phase_time is None
            while blocks and self.steps_taken < min(stop, self._recorded_at + EAGER_STEPS):
                self.step_once()
            # eager steps only to reach a multiple of GRAPH_STEPS (which divides ADAPT_STEPS), so
            # that the blocks end on the rule's ticks: the same steps either way, bit for bit
            while blocks and self.steps_taken < stop and self.steps_taken % GRAPH_STEPS:
                self.step_once()
            while blocks and stop - self.steps_taken >= GRAPH_STEPS:
                self.step_block()
            while self.steps_taken < stop:
                self.step_once()
            if self.steps_taken == tick:
                self._adapt()
        self.wp.synchronize_device(self.device)
        self.wall_time += time.perf_counter() - start
        self._check()

    def _check(self) -> None:
        from ..kernels.md import flag_error

        where = f"at step {self.step} (t = {self.time:.6g}), or in the sample interval before it"
        message = flag_error(self.flags.numpy(), where, self.scene["md"], self.model.list_radius)
        if message:
            raise SimulationError(message)
        worst = float(self.overlap.numpy().max())
        if not math.isfinite(worst) or worst > self.max_overlap * DIAMETER:
            raise SimulationError(
                f"cores overlap by {worst:.3g} d {where}, more than md.max_overlap = "
                f"{self.max_overlap}: the time step {self.dt:.3g} is too large or the core too soft; lower md.dt "
                "or raise md.stiffness"
            )

    def _adapt(self) -> None:
        """The adaptive core's rule, on the engine's clock (`ADAPT_STEPS`): the level
        `MDModel.stiffness_level` asks for at the temperature the gas would have with its
        potential energy returned to motion, 2 (E_kin + E_pot) / 3N (collisions in progress
        hold kinetic energy in the cores). A change acts on contacts that begin after it:
        each contact keeps the stiffness it began with (`wetmd.kernels.forces`), so no
        collision gains or loses energy by it and nothing is booked."""
        if not self.model.adaptive_stiffness or not self.model.wet:
            return
        v = self.v.numpy().astype(np.float64)
        kinetic = 0.5 * MASS * float(np.einsum("ij,ij->", v, v))
        level = self.model.stiffness_level(2.0 * (kinetic + self._potential_energy()) / (3.0 * self.n))
        if level != self.model.level:
            self.t_start, self.steps_base = self.time, self.steps_taken
            self._set_level(level)

    def _set_level(self, level: int) -> None:
        """Softened `level` times (`MDModel.at_level`): new launch parameters and dt, the
        launches recorded again and the graph captured again at its next use."""
        from ..kernels.md import fill_params

        self.model = self.base_model.at_level(level)
        self.dt = self.model.dt
        fill_params(self.model, into=self.params)  # the one value the list, the table and the launches hold
        self._graph = None
        self._record()
        self._bound_speeds()  # they grow with dt

    def synchronize(self) -> None:
        """Rebuild the neighbour list and recompute the forces at the present positions.

        Forces and bridge decisions are unchanged (the force kernel is idempotent at
        fixed positions); only the neighbour order, and so the rounding of the force
        sums, is reset. The driver does this at every sample, so a run restored from
        any sample's checkpoint continues bit for bit on the same device and precision.
        """
        self._rebuild(sort=True)
        self._forces()

    def clock(self) -> MDClock:
        """The engine's clock and ledger now."""
        return MDClock(t_start=self.t_start, steps_taken=self.steps_taken, steps_base=self.steps_base,
                       step_offset=self.step_offset, level=self.model.level, rebuilds=self.rebuilds,
                       ruptures=self.rupture_count(), dissipated_before=self.dissipated_before,
                       wall_time=self.wall_time)

    def checkpoint(self) -> dict:
        """Everything `restore` needs (call right after `synchronize`), in native precision:
        the particles' arrays, the bridges with their latches, and the `clock` whole."""
        bridges, latches = self._bridges()
        return {
            "positions": self._by_id(self.x), "velocities": self._by_id(self.v), "images": self._by_id(self.image),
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
        return self.t_start + (self.steps_taken - self.steps_base) * self.dt

    @property
    def step(self) -> int:
        """Steps since the run's origin: those of the initial state plus this engine's."""
        return self.step_offset + self.steps_taken

    def _by_id(self, array) -> np.ndarray:
        """`array` on the host, row p for particle p (slots hold particles in cell order)."""
        values = array.numpy()
        out = np.empty_like(values)
        out[self.ids.numpy()] = values
        return out

    def state(self) -> State:
        """The current state as host arrays (float64), in particle order, positions in the
        box (the device wraps them only at list rebuilds: here the host does)."""
        pairs, _ = self._bridges()
        positions, images = self.box.wrap(self._by_id(self.x).astype(np.float64), self._by_id(self.image))
        return State(
            positions, self._by_id(self.v).astype(np.float64), self.box.length, images, pairs, self.time,
            self.step, self.rupture_count(), self.dissipated_energy(), self.model.stiffness,
        )

    def _bridges(self) -> tuple[np.ndarray, np.ndarray]:
        """(the bridged pairs in particle ids, their stiffness latches), collected from the
        list slots into the table now."""
        self.bridge_table.collect(self.neighbor_list.neighbors, self.neighbor_list.latches, self.flags)
        self._check()  # a table overflow is flagged where the table is written: at a rebuild, and here
        return self.bridge_table.pairs_and_latches(self.ids.numpy())

    def rupture_count(self) -> int:
        return self.ruptures_before + int(self.ruptures.numpy().sum())

    def dissipated_energy(self) -> float:
        """E_diss = dE * ruptures [energy] (bridged potential at d_c, removed at rupture)."""
        return self.rupture_energy * self.rupture_count() + self.dissipated_before

    def observables(self) -> dict[str, float]:
        """Scalar observables now; ``max_overlap`` is the deepest core overlap [d] since the
        previous call (the call starts a new interval)."""
        v = self._by_id(self.v).astype(np.float64)
        worst = float(self.overlap.numpy().max())
        self.overlap.zero_()  # the maximum is per sample interval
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

        counts = self.well_events.tally.numpy()  # the other laws' stub stays zero
        if clear:
            self.well_events.tally.zero_()
        return {"events": int(counts[EVENTS]), "rounds": int(counts[ROUNDS] - counts[EMPTY_ROUNDS]),
                "steps_with_candidates": int(counts[EMPTY_ROUNDS]), "closure_passes": int(counts[PASSES]),
                "candidates": int(counts[CANDIDATES])}

    def _potential_energy(self) -> float:
        """E_pot now [dE], summed in particle order (a host read). The steps compute
        forces only; the energy kernel runs here, at the positions of the last step's
        forces, which it leaves as they are (the force kernel is idempotent there)."""
        self._forces()
        return float(self._by_id(self.potential).astype(np.float64).sum())

    def metadata(self) -> dict:
        """The device and the scene's resolved model, field by field (`MDModel.metadata`; with
        the adaptive stiffness the stiffness and dt in force are observables, per sample)."""
        return {"device": str(self.device), **self.base_model.metadata()}
