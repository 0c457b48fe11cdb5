"""The bridge table on the device: bridged partners per particle, the form in which bridges
outlive a list rebuild, a reorder and a sample. Between rebuilds the force kernel keeps
the bridge state in the order of each neighbour row (its first ``bridged_slots[i]`` slots
are the bridged pairs); `collect_bridges` writes them into the table before each rebuild
(and for a read-out), `build_neighbors` puts the table's pairs first in the new rows,
and `remap_bridges` renames partners after a reorder. Launched by
`wetmd.md.bridges.BridgeTable`."""

from typing import NamedTuple

import warp as wp

from .features import Features
from .flags import BRIDGE_OVERFLOW
from .geometry import INDEX_BITS, INDEX_MASK
from .params import kernel_types


class BridgeKernels(NamedTuple):
    """The bridge table's kernels of one feature set."""

    collect_bridges: object
    remap_bridges: object


def bridge_kernels(features: Features, module: str) -> BridgeKernels:
    """The `BridgeKernels` of one feature set, in Warp module `module`."""
    layout = features.layout
    T, V, P = kernel_types(features)
    MODULE = module
    HALF = layout == "half"
    LATCH_MASK = ~INDEX_MASK

    @wp.func
    def append_partner(bridge_rows: wp.array2d(dtype=wp.int32), bridge_count: wp.array(dtype=wp.int32),
                       owner: int, partner: int, flags: wp.array(dtype=wp.int32), p: P):
        """Add `partner` to row `owner`; where the row is full, flag the overflow with the
        count so far (the count goes on, so the flag ends at the row's true count; readers
        take at most `max_bridges`)."""
        a = wp.atomic_add(bridge_count, owner, 1)
        if a < p.max_bridges:
            bridge_rows[owner, a] = partner
        else:
            wp.atomic_max(flags, BRIDGE_OVERFLOW, a + 1)

    @wp.kernel(module=MODULE, enable_backward=False)
    def collect_bridges(
        neighbors: wp.array2d(dtype=wp.int32), bridged_slots: wp.array(dtype=wp.int32),
        latches: wp.array2d(dtype=wp.int32),
        bridge_rows: wp.array2d(dtype=wp.int32), bridge_count: wp.array(dtype=wp.int32),
        flags: wp.array(dtype=wp.int32), p: P,
    ):
        """Row i of the table: the partners in i's bridged list slots, in slot order, each
        entry the partner's index with the slot's stiffness latch above it (bits
        INDEX_BITS and up: a contact in progress keeps its stiffness through a rebuild).
        With the half layout a slot holds the pair for both rows: the counts start at zero
        (cleared by the launcher) and both rows take it (the CPU runs the threads in turn)."""
        i = wp.tid()
        if wp.static(HALF):
            for n in range(bridged_slots[i]):
                j = neighbors[i, n] & INDEX_MASK
                latch = latches[i, n] << INDEX_BITS
                append_partner(bridge_rows, bridge_count, i, j | latch, flags, p)
                append_partner(bridge_rows, bridge_count, j, i | latch, flags, p)
        else:
            count = bridged_slots[i]
            for n in range(wp.min(count, p.max_bridges)):
                bridge_rows[i, n] = (neighbors[i, n] & INDEX_MASK) | (latches[i, n] << INDEX_BITS)
            if count > p.max_bridges:
                wp.atomic_max(flags, BRIDGE_OVERFLOW, count)
            bridge_count[i] = wp.min(count, p.max_bridges)

    @wp.kernel(module=MODULE, enable_backward=False)
    def remap_bridges(
        order: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32),
        bridges: wp.array2d(dtype=wp.int32), bridge_count: wp.array(dtype=wp.int32),
        bridges_out: wp.array2d(dtype=wp.int32), bridge_count_out: wp.array(dtype=wp.int32),
    ):
        """The bridge rows of `permute`'s order, partners renamed to their new slots (latches kept)."""
        k = wp.tid()
        i = order[k]
        count = wp.min(bridge_count[i], bridges.shape[1])  # an overflowed row: its first max_bridges
        for b in range(count):
            entry = bridges[i, b]
            bridges_out[k, b] = inverse[entry & INDEX_MASK] | (entry & LATCH_MASK)
        bridge_count_out[k] = count

    return BridgeKernels(collect_bridges, remap_bridges)
