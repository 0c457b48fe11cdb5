"""The MD engine's device state: the particles' arrays and the lists a step fills, as the
structs the kernels take (`wetmd.kernels.buffers`), with the well law's event buffers.

Every array is allocated here once, in slot order (``particles.ids[slot]`` names the
particle in each slot); a reorder copies values back into the same arrays, so the recorded
launches and a captured graph stay valid. Units: positions [d], velocities [d / tau],
forces [dE / d], energies [dE].
"""

from __future__ import annotations

import numpy as np

from ..box import Box
from ..kernels.buffers import buffer_structs, filled
from ..state import State
from ..units import MASS

PAIRS_PER_PARTICLE = 6
"""Slots per particle of the lists of contacts and of pairs owed work: a sphere touches at
most 12 others."""


class MDState:
    """The device arrays of one engine's particles and of its step's lists.

    Args:
        wp: the Warp module. model: the `MDModel`. kernels: its `Kernels` (which lists the
            feature set needs). device: the Warp device. box: the `Box`. state: the initial
            state (positions wrapped into the box here). bridged_slots: each particle's
            row's bridged slots (the bridge table's, which the well's closure reads).

    Attributes: ``particles`` (what a reorder moves), ``potential`` (per particle, at
    read-outs), ``paid`` (what the closing half kick adds), ``owed`` (the step's pairs owed
    missed work), ``contacts`` (the bridged contacts at the step's end), ``flags`` (the
    error flags, `wetmd.kernels.flags`), ``well`` (the well law's event buffers,
    `wetmd.kernels.well_events.well_struct`; one-slot stubs for the other laws).
    """

    def __init__(self, wp, model, kernels, device, box: Box, state: State, bridged_slots):
        from ..kernels.md import FLAG_COUNT, scalar_type, vector_type

        self.wp, self.device = wp, device
        self.n = n = state.n_particles
        self.np_dtype = np.float64 if model.precision == "float64" else np.float32
        T, V = scalar_type(model.precision), vector_type(model.precision)
        structs = buffer_structs(model.precision)
        positions, images = box.wrap(state.positions, state.images)
        self.particles = filled(
            structs.particles, x=self._array(positions, V), v=self._array(state.velocities, V),
            f=wp.zeros(n, dtype=V, device=device), image=wp.array(images.astype(np.int32), dtype=wp.vec3i, device=device),
            ruptures=wp.zeros(n, dtype=wp.int64, device=device), overlap=wp.zeros(n, dtype=T, device=device),
            ids=wp.array(np.arange(n, dtype=np.int32), dtype=wp.int32, device=device),
            shift=wp.zeros(n, dtype=V, device=device))
        self.potential = wp.zeros(n, dtype=T, device=device)
        # the pairs owed missed work (force jumps, contacts begun and ended, the well's events beside
        # a core force), and with the well law its candidates at d_c; the contacts at a step's end (the
        # laws without force jumps). A dry gas keeps one slot of each, which its kernels take unread
        owed = PAIRS_PER_PARTICLE * n if kernels.apply_jumps is not None else 1
        contacts = PAIRS_PER_PARTICLE * n if kernels.settle_exits is not None else 1
        self.owed = filled(structs.pairs, i=wp.zeros(owed, dtype=wp.int32, device=device),
                           j=wp.zeros(owed, dtype=wp.int32, device=device), de=wp.zeros(owed, dtype=T, device=device),
                           dv=wp.zeros(owed, dtype=V, device=device), count=wp.zeros(1, dtype=wp.int32, device=device))
        self.contacts = filled(structs.contacts, i=wp.zeros(contacts, dtype=wp.int32, device=device),
                               j=wp.zeros(contacts, dtype=wp.int32, device=device),
                               r=wp.zeros(contacts, dtype=T, device=device),
                               scale=wp.zeros(contacts, dtype=T, device=device),
                               count=wp.zeros(1, dtype=wp.int32, device=device))
        self.paid = wp.zeros(n if kernels.apply_jumps is not None else 1, dtype=V, device=device)
        self.flags = wp.zeros(FLAG_COUNT, dtype=wp.int32, device=device)
        self.well = self._well_buffers(model, kernels, T, V, bridged_slots)

    def _array(self, values: np.ndarray, dtype):
        return self.wp.array(values.astype(self.np_dtype), dtype=dtype, device=self.device)

    def _well_buffers(self, model, kernels, T, V, bridged_slots):
        """The well's event buffers: over the list of pairs owed work (its candidates) and per
        particle; one-slot stubs for the other laws, whose kick and drift take some of them
        unread."""
        from ..kernels.well_events import LOOP_FLAGS, TALLIES, well_struct

        wp, dev = self.wp, self.device
        well = kernels.well is not None
        n = self.n if well else 1
        entries = len(self.owed.i) if well else 1
        w = well_struct(model.precision)()
        w.pairs = self.owed
        w.start = wp.zeros(entries, dtype=V, device=dev)
        w.time = wp.zeros(entries, dtype=T, device=dev)
        w.bridged = wp.zeros(entries, dtype=wp.int32, device=dev)
        w.impulse = wp.zeros(n, dtype=V, device=dev)
        w.shift = self.particles.shift
        w.clock = wp.zeros(n, dtype=T, device=dev)
        w.label = wp.full(n, -1, dtype=wp.int32, device=dev)
        for name in ("bound_prev", "bound_now", "energy", "best_time", "speed_bound", "far_sq"):
            setattr(w, name, wp.zeros(n, dtype=T, device=dev))
        w.fastest = wp.zeros(1, dtype=T, device=dev)
        w.best_tie = wp.zeros(n, dtype=wp.int64, device=dev)
        w.counted = wp.zeros(n, dtype=wp.int64, device=dev)
        w.epoch = wp.zeros(1, dtype=wp.int64, device=dev)
        w.best_code = wp.zeros(n, dtype=wp.int64, device=dev)
        w.ids = self.particles.ids
        w.bridged_slots = bridged_slots
        behind = model.max_bridges if well and model.half_list else 1
        w.reverse = wp.zeros((n, behind), dtype=wp.int32, device=dev)
        w.reverse_count = wp.zeros(n, dtype=wp.int32, device=dev)
        w.visited = wp.zeros(n, dtype=wp.int64, device=dev)
        w.loops = wp.zeros(LOOP_FLAGS, dtype=wp.int32, device=dev)
        w.tally = wp.zeros(TALLIES, dtype=wp.int64, device=dev)
        return w

    def by_id(self, array) -> np.ndarray:
        """`array` on the host, row p for particle p (slots hold particles in cell order)."""
        values = array.numpy()
        out = np.empty_like(values)
        out[self.particles.ids.numpy()] = values
        return out

    def kinetic_energy(self, in_particle_order: bool = True) -> float:
        """E_kin [dE], summed in float64 in particle order (the run's observable) or in slot
        order (the adaptive rule's, which reads no ids)."""
        v = self.by_id(self.particles.v) if in_particle_order else self.particles.v.numpy()
        v = v.astype(np.float64)
        return 0.5 * MASS * float(np.einsum("ij,ij->", v, v))

    def event_tally(self, clear: bool = False) -> dict[str, int]:
        """The well law's events at d_c since the start (or the last `clear`): events applied,
        rounds that applied one, steps with candidates, closure passes, candidates listed
        (`wetmd.kernels.well_events`; all 0 for the other laws). A host read."""
        from ..kernels.well_events import (
            CANDIDATES,
            EMPTY_ROUNDS,
            EVENTS,
            PASSES,
            ROUNDS,
        )

        counts = self.well.tally.numpy()  # the other laws' stub stays zero
        if clear:
            self.well.tally.zero_()
        return {"events": int(counts[EVENTS]), "rounds": int(counts[ROUNDS] - counts[EMPTY_ROUNDS]),
                "steps_with_candidates": int(counts[EMPTY_ROUNDS]), "closure_passes": int(counts[PASSES]),
                "candidates": int(counts[CANDIDATES])}
