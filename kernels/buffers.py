"""The MD's device buffers grouped as `@wp.struct`s, one argument each for the kernels that
walk lists (the force kernel, the payments, the list build, the reorder).

Each struct holds references to arrays that its host owner allocates once
(`wetmd.md.device_state.MDState`, `wetmd.md.neighbors.NeighborList`,
`wetmd.md.bridges.BridgeTable`); a reorder copies the permuted values back into the same
arrays, so a struct value, the launches recorded with it and a captured graph stay valid
for the engine's life. The per-particle kernels of every step (kick, drift, walls) take
their arrays one by one instead: a CPU thread copies its arguments, and a struct is copied
whole.

Units: positions [d], velocities [d / tau], forces [dE / d], energies [dE].
"""

from functools import lru_cache
from typing import NamedTuple

import warp as wp

from .params import scalar_type, vector_type


class BufferStructs(NamedTuple):
    """The struct classes of one precision."""

    particles: type  # what a reorder moves, per particle slot
    rows: type  # the neighbour rows and the list of particles with neighbours
    bridges: type  # the bridge state: per row, and the table that outlives a rebuild
    pairs: type  # the pairs owed missed work in a step (and the well law's candidates)
    contacts: type  # the bridged contacts at the end of a step (laws without force jumps)


@lru_cache(maxsize=None)
def buffer_structs(precision: str) -> BufferStructs:
    """The `BufferStructs` of `precision` ('float64' or 'float32'), one class each per precision."""
    T, V = scalar_type(precision), vector_type(precision)

    @wp.struct
    class Particles:
        x: wp.array(dtype=V)  # position [d], in the box up to half the skin
        v: wp.array(dtype=V)  # velocity [d / tau]
        f: wp.array(dtype=V)  # force [dE / d]
        image: wp.array(dtype=wp.vec3i)  # periodic images crossed
        ruptures: wp.array(dtype=wp.int64)  # ruptures counted in the particle's rows
        overlap: wp.array(dtype=T)  # deepest core overlap since the last read [d]
        ids: wp.array(dtype=wp.int32)  # the particle in the slot
        shift: wp.array(dtype=V)  # the well law's shift of the step's drift [d] (zero otherwise)

    @wp.struct
    class Rows:
        neighbors: wp.array2d(dtype=wp.int32)  # row i: its partners' slots (`wetmd.kernels.geometry`)
        neighbor_count: wp.array(dtype=wp.int32)
        latches: wp.array2d(dtype=wp.int32)  # beside each slot: level + 1 of its contact, 0 for none
        active: wp.array(dtype=wp.int32)  # the particles with neighbours, any order
        active_count: wp.array(dtype=wp.int32)
        reach_count: wp.array(dtype=wp.int32)  # neighbours in either layout: 0 flies free
        x_ref: wp.array(dtype=V)  # positions at the last build [d]

    @wp.struct
    class Bridges:
        bridged_slots: wp.array(dtype=wp.int32)  # row i's first slots that are bridged
        bridges_now: wp.array(dtype=wp.int32)  # bridges per particle at a read-out
        table: wp.array2d(dtype=wp.int32)  # partners per particle, latch above the index
        table_count: wp.array(dtype=wp.int32)

    @wp.struct
    class Pairs:
        i: wp.array(dtype=wp.int32)
        j: wp.array(dtype=wp.int32)
        de: wp.array(dtype=T)  # work owed [dE]
        dv: wp.array(dtype=V)  # and owed . (F_j - F_i) with the end-of-step forces [d]
        count: wp.array(dtype=wp.int32)

    @wp.struct
    class Contacts:
        i: wp.array(dtype=wp.int32)
        j: wp.array(dtype=wp.int32)
        r: wp.array(dtype=T)  # the pair's distance at the step's end [d]
        scale: wp.array(dtype=T)  # its core's stiffness over the present one's
        count: wp.array(dtype=wp.int32)

    return BufferStructs(Particles, Rows, Bridges, Pairs, Contacts)


def filled(struct_class, **arrays):
    """A value of `struct_class` with its fields set from `arrays` (every field, by name)."""
    value = struct_class()
    missing = set(struct_class.vars) - set(arrays)
    if missing:
        raise TypeError(f"{struct_class.__name__}: no array for {', '.join(sorted(missing))}")
    for name, array in arrays.items():
        setattr(value, name, array)
    return value


def empty_like(struct_class, value, wp):
    """A value of `struct_class` whose arrays are new, uninitialised, shaped as `value`'s."""
    return filled(struct_class, **{name: wp.empty_like(getattr(value, name)) for name in struct_class.vars})
