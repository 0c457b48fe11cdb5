"""The MD's velocity-Verlet step on the device: its recorded launches, in order, and the
captured graph of `GRAPH_STEPS` steps.

One step, in this order:

1. ``kick_drift``: v += F dt/2m, x += v dt, elastic walls; sets the device flag
   ``rebuild`` if a particle moved more than half the skin since the last build. With
   the well law its events at d_c first (`wetmd.kernels.well_events`: the candidates,
   closed under what events can do, then rounds of each group's earliest event, from the
   velocities the kick will give, in time order); ``kick_drift`` then moves the particles
   no candidate pair holds and ``drift_joined`` the others (the kick and the flight the
   event-driven engine makes). In a wet gas whose law has no force jumps,
   ``settle_exits`` then lists the contacts the drift ended, with their missed work;
2. if that flag is set, the list rebuild (`wetmd.md.neighbors.NeighborList`), then
   ``clear_idle`` zeroes force and energy of the particles left without neighbours;
3. ``forces``: forces, bridge formation and rupture from the new positions, the contacts
   that began and the crossings of a force jump, with their missed work;
4. with the well law ``clear_shifts`` (the events' position shifts, read by step 3); in a
   wet gas ``apply_jumps`` (the step's missed work, `wetmd.kernels.forces.payment_kernels`),
   then ``kick``: v += F dt/2m and the payments (with the well law also the next drift's
   speed bounds).

Two ways to run it, bit for bit the same trajectory: eager (`step_once`: one host read of
the rebuild flag) and device-resident (`step_block`: the steps captured once as a Warp
graph, the rebuild under ``wp.capture_if``, the well's loops under ``wp.capture_while``).
The kernels that walk lists read their counts on the device (grid-stride loops: N threads
on CUDA, one on the CPU, where threads run one after the other and each empty one would
cost a call).
"""

from __future__ import annotations

import time

GRAPH_STEPS = 32
"""Steps per captured graph."""
EAGER_STEPS = 8 * GRAPH_STEPS
"""Steps taken eagerly after the launches are recorded (at the start and at each change of
dt) before a graph is captured: a capture costs about a millisecond per launch on the CPU,
more than a short run gains from it."""


class Stepper:
    """The step of one engine: its launches recorded once (packing arguments costs more than
    a small kernel) and again at each change of dt (`record`), and the graph captured at the
    first `step_block` after that.

    Args:
        wp: the Warp module. kernels: the feature set's `Kernels`. device: Warp device.
        params: the launch parameters. data: the `MDState`. neighbor_list: the
            `NeighborList`. bridge_table: the `BridgeTable`.
    """

    def __init__(self, wp, kernels, device, params, data, neighbor_list, bridge_table):
        self.wp, self.kernels, self.device, self.params = wp, kernels, device, params
        self.data, self.neighbor_list, self.bridge_table = data, neighbor_list, bridge_table
        self.threads = 1 if device.is_cpu else data.n  # the grid-stride kernels' launch dimension
        self.captured = None
        self.recorded_at = 0  # the engine's step count at the last `record`
        self.phase_time = None  # seconds per phase while profiling
        self._phase_start = 0.0
        if kernels.rename_events is not None:  # a reorder between a step's events and their payment
            neighbor_list.on_reorder.append(lambda inverse: wp.launch(
                kernels.rename_events, self.threads, inputs=[inverse, data.owed, self.threads], device=device))

    def record(self, dt: float, steps_taken: int) -> None:
        """Record the per-step launches for the time step `dt` [tau], at the engine's step
        `steps_taken`; the graph is captured again at its next use."""
        wp, k, nl, bt, data = self.wp, self.kernels, self.neighbor_list, self.bridge_table, self.data
        self.captured, self.recorded_at = None, steps_taken
        particles, w, threads = data.particles, data.well, self.threads

        def record(kernel, inputs, dim=data.n):
            return wp.launch(kernel, dim, inputs=inputs, device=self.device, record_cmd=True)

        x, v, f = particles.x, particles.v, particles.f
        self._kick_drift = record(k.kick_drift, [x, v, f, nl.rows.x_ref, dt, nl.rebuild_flag, self.params, w.label,
                                                 threads], dim=threads)
        self._kick = record(k.kick, [v, f, data.paid, w.speed_bound, w.fastest, bt.slots.bridged_slots,
                                     w.reverse_count, nl.rows.active, nl.rows.active_count, dt, threads], dim=threads)
        self._bound_launch = None if k.well_drift is None else record(
            k.well_drift.bound_speeds, [v, f, w.speed_bound, w.fastest, bt.slots.bridged_slots, w.reverse_count,
                                        nl.rows.active, nl.rows.active_count, dt, threads], dim=threads)
        force_inputs = [nl.rows, bt.slots, particles, data.potential, data.owed, data.contacts, w, self.params, dt,
                        threads]
        self._force_launch = record(k.forces, force_inputs, dim=threads)
        self._energy_launch = record(k.forces_and_energy, force_inputs, dim=threads)
        self.well_launches = None if k.well is None else self._record_well(record, dt)

        def then_cleared(count):
            """After a list's kernel on CUDA, the launch that clears its count (the CPU's one
            thread clears it itself)."""
            return [] if self.device.is_cpu else [record(k.clear_count, [count], dim=1)]

        self._jump_launches = [] if k.apply_jumps is None else [record(
            k.apply_jumps, [data.owed, x, v, f, data.paid, dt, data.flags, self.params, threads], dim=threads),
            *then_cleared(data.owed.count)]
        self._exit_launches = [] if k.settle_exits is None else [record(
            k.settle_exits, [data.contacts, x, data.owed, data.flags, self.params, threads], dim=threads),
            *then_cleared(data.contacts.count)]
        nl.record_build()
        self._clear_idle = record(k.clear_idle, [nl.rows.reach_count, f, data.potential])

    def _record_well(self, record, dt: float):
        """The well's recorded launches: (the candidates' listing, the closure pass, one round,
        the drift of the candidates' particles), each but the last a list in order; and
        ``_clear_shifts``."""
        from ..kernels.well_events import (
            CHANGED,
            GROWING,
            JOINS_PER_PASS,
            PENDING,
            SCRATCH,
        )

        k, nl, bt, data, threads = self.kernels, self.neighbor_list, self.bridge_table, self.data, self.threads
        x, v, f, w, flags = data.particles.x, data.particles.v, data.particles.f, data.well, data.flags
        rows = [nl.rows.active, nl.rows.active_count, x, v, f, nl.rows.neighbors, bt.slots.bridged_slots, w, dt,
                self.params, threads]
        on_list = [w, flags, threads]
        self._loop_flags = w.loops[GROWING:GROWING + 1], w.loops[PENDING:PENDING + 1]  # the loops' conditions
        joins = [record(k.well.join_labels, [w, flags, CHANGED if last else SCRATCH, threads], dim=threads)
                 for last in [False] * (JOINS_PER_PASS - 1) + [True]]
        more = [x, v, f, nl.rows.neighbors, bt.slots.bridged_slots, w, flags, dt, self.params, threads]
        closure = joins + [record(kernel, more if kernel is k.well.list_more else on_list, dim=threads)
                           for kernel in k.well.closure()]
        rounds = [record(k.well.reset_best, on_list, dim=threads),
                  record(k.well.crossing_times, [v, f, w, flags, dt, self.params, threads], dim=threads),
                  record(k.well.break_ties, [x, w, flags, self.params, threads], dim=threads),
                  record(k.well.break_codes, [x, w, flags, self.params, threads], dim=threads),
                  record(k.well.apply_events, [x, v, f, w, nl.rows.neighbors, bt.slots.bridged_slots,
                                               nl.rows.latches, data.particles.ruptures, flags, dt, self.params,
                                               threads], dim=threads)]
        drift = record(k.well_drift.drift_joined, [x, v, f, w, nl.rows.x_ref, dt, nl.rebuild_flag, self.params,
                                                   threads], dim=threads)
        self._clear_shifts = record(k.well_drift.clear_shifts, [w, threads], dim=threads)
        return [record(k.well.list_candidates, rows, dim=threads)], closure, rounds, drift

    def rebuild(self, forced: bool = False, collect: bool = True) -> None:
        """The list rebuild (`NeighborList.rebuild_on_device`), then zero force and energy
        of the particles it left without neighbours (the force kernel visits the others)."""
        self.neighbor_list.rebuild_on_device(forced=forced, collect=collect)
        self._clear_idle.launch()

    def read_out_forces(self) -> None:
        """Forces and potential energy at the present positions outside a step: the read-out
        kernel, which takes the same decisions as the steps' kernel (the well law's events
        belong to a step's drift, not here) and lists the same contacts; then the speed
        bounds of the next drift."""
        self.data.contacts.count.zero_()
        self._energy_launch.launch()
        self.bound_speeds()

    def bound_speeds(self) -> None:
        """The well law's speed bounds for the next drift, outside a step (the closing kick
        writes them in a step): after a read-out, a reorder or a change of dt."""
        if self._bound_launch is not None:
            self.data.well.fastest.zero_()
            self._bound_launch.launch()

    def _kick_and_drift(self) -> None:
        """The first half kick and the drift; with the well law its events at d_c between
        them: the candidates, their closure and the rounds, each loop on the device
        (``wp.capture_while``; read on the host in eager steps)."""
        if self.well_launches is None:
            self._kick_drift.launch()
        else:
            listing, closure, rounds, drift = self.well_launches
            growing, pending = self._loop_flags
            for launch in listing:
                launch.launch()
            self.wp.capture_while(growing, lambda: [launch.launch() for launch in closure])
            self.wp.capture_while(pending, lambda: [launch.launch() for launch in rounds])
            self._kick_drift.launch()  # the particles no candidate pair holds
            drift.launch()
        for launch in self._exit_launches:
            launch.launch()

    def _close_step(self) -> None:
        """The closing half kick; in a wet gas, the missed work of the step's crossings owed
        before it, which it pays."""
        if self.well_launches is not None:
            self._clear_shifts.launch()
        for launch in self._jump_launches:
            launch.launch()
        self._kick.launch()

    def step_once(self) -> None:
        """One eager step (one host read of the rebuild flag)."""
        mark = self._mark
        self._kick_and_drift()
        mark("integration")
        if self.neighbor_list.rebuild_flag.numpy()[0]:
            self.rebuild()
        mark("neighbours")
        self._force_launch.launch()
        mark("forces")
        self._close_step()
        mark("integration")

    def take(self, steps: int, stop: int, blocks: bool) -> None:
        """The steps from the engine's step count `steps` to `stop`: eagerly for EAGER_STEPS
        after the last `record` and up to a multiple of GRAPH_STEPS, then in captured blocks
        (`step_block`), the rest eagerly; every step eagerly where `blocks` is False or while
        profiling. The same steps either way, bit for bit; blocks end on multiples of
        GRAPH_STEPS, so a `stop` on one ends a block."""
        blocks = blocks and self.phase_time is None
        while blocks and steps < min(stop, self.recorded_at + EAGER_STEPS):
            self.step_once()
            steps += 1
        while blocks and steps < stop and steps % GRAPH_STEPS:
            self.step_once()
            steps += 1
        while blocks and stop - steps >= GRAPH_STEPS:
            self.step_block()
            steps += GRAPH_STEPS
        while steps < stop:
            self.step_once()
            steps += 1

    def step_block(self) -> None:
        """GRAPH_STEPS device-resident steps: one graph launch (captured at the first call)."""
        wp = self.wp
        if self.captured is None:
            wp.capture_begin(device=self.device, force_module_load=False)
            try:
                for _ in range(GRAPH_STEPS):
                    self._kick_and_drift()
                    wp.capture_if(self.neighbor_list.rebuild_flag, on_true=self.rebuild)
                    self._force_launch.launch()
                    self._close_step()
            finally:
                self.captured = wp.capture_end(device=self.device)
        wp.capture_launch(self.captured)

    def profile(self, enabled: bool = True) -> dict | None:
        """Start (or stop) timing the phases of `step_once`; returns the seconds per phase so
        far. Profiling synchronises the device after every phase: the split, not the rate."""
        self.phase_time = {"integration": 0.0, "neighbours": 0.0, "forces": 0.0} if enabled else None
        self._phase_start = time.perf_counter()
        return self.phase_time

    def _mark(self, phase: str) -> None:
        if self.phase_time is not None:
            self.wp.synchronize_device(self.device)
            now = time.perf_counter()
            self.phase_time[phase] += now - self._phase_start
            self._phase_start = now
