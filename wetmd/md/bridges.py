"""The bridge state on the device, host side; the launcher of `wetmd.kernels.bridges`.

Two forms (see `wetmd.kernels.bridges`): between list rebuilds the force kernel keeps
the bridged pairs first in each particle's neighbour row (``bridged_slots`` of them;
``bridges_now`` counts each particle's bridges at a read-out); the table of
partners per particle (``rows``, ``counts``) carries bridges through a rebuild and a
reorder, takes an initial state's pairs, and is what the read-out reads.
"""

from __future__ import annotations

import numpy as np

from ..kernels.geometry import INDEX_BITS, INDEX_MASK
from ..state import normalise_pairs


class BridgeTable:
    """Bridges of one engine's particles.

    Args:
        wp: the Warp module. kernels: the feature set's `Kernels`. device: Warp device.
        params: the launch parameters. n: particles. capacity: ``md.max_bridges``.
        wet: False keeps 1 x 1 stubs.
        half: the list holds each pair once (`MDModel.half_list`). precision: the kernels'.

    ``slots`` is the `Bridges` struct of its arrays (`wetmd.kernels.buffers`).
    """

    def __init__(self, wp, kernels, device, params, n: int, capacity: int, wet: bool, half: bool, precision: str):
        from ..kernels.buffers import buffer_structs, filled

        self.wp, self.kernels, self.device, self.params = wp, kernels, device, params
        self.n, self.capacity, self.wet, self.half = n, capacity, wet, half
        rows = n if wet else 1
        self.slots = filled(buffer_structs(precision).bridges,
                            table=wp.zeros((rows, capacity if wet else 1), dtype=wp.int32, device=device),
                            table_count=wp.zeros(rows, dtype=wp.int32, device=device),
                            bridged_slots=wp.zeros(rows, dtype=wp.int32, device=device),
                            bridges_now=wp.zeros(rows, dtype=wp.int32, device=device))
        self.rows, self.counts = self.slots.table, self.slots.table_count
        self._spare_rows, self._spare_counts = wp.empty_like(self.rows), wp.empty_like(self.counts)

    def load(self, pairs: np.ndarray, latches: np.ndarray | None = None) -> None:
        """Fill the table with `pairs` (particle ids = slots: call before any reorder) and
        their stiffness latches (`latches`, one per pair, level + 1 of a contact in progress,
        0 for none; all 0 if not given); the list slots take them at the first build."""
        pairs = normalise_pairs(pairs) if latches is None else np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        if not len(pairs):
            return
        latches = np.zeros(len(pairs), dtype=np.int64) if latches is None else np.asarray(latches, dtype=np.int64)
        entries = np.concatenate([pairs[:, 1], pairs[:, 0]]) | (np.concatenate([latches, latches]) << INDEX_BITS)
        if not self.wet:
            raise ValueError("the initial state has bridges but capillary.rupture_energy = 0 (dry scene)")
        table = np.full((self.n, self.capacity), -1, dtype=np.int32)
        count = np.zeros(self.n, dtype=np.int32)
        for i, j in zip(np.concatenate([pairs[:, 0], pairs[:, 1]]), entries):
            if count[i] == self.capacity:
                raise ValueError(
                    f"particle {i} has more than md.max_bridges = {self.capacity} bridges in the initial state; "
                    "raise md.max_bridges"
                )
            table[i, count[i]] = j
            count[i] += 1
        self.rows.assign(table)
        self.counts.assign(count)

    def collect(self, rows, flags) -> None:
        """Write the list slots' bridge state and stiffness latches (`rows`, the list's `Rows`)
        into the table (before a rebuild, for a read-out)."""
        if self.wet:
            if self.half:
                self.counts.zero_()  # the half list's slots add to both rows
            self.wp.launch(self.kernels.collect_bridges, self.n, inputs=[
                rows.neighbors, self.slots.bridged_slots, rows.latches, self.rows, self.counts, flags, self.params,
            ], device=self.device)

    def remap(self, order, inverse) -> None:
        """Rename the partners after a reorder (slot k took old slot order[k])."""
        if not self.wet:
            return
        wp = self.wp
        wp.launch(self.kernels.remap_bridges, self.n,
                  inputs=[order, inverse, self.rows, self.counts, self._spare_rows, self._spare_counts],
                  device=self.device)
        wp.copy(self.rows, self._spare_rows)
        wp.copy(self.counts, self._spare_counts)

    def pairs_and_latches(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The bridged pairs of the table, as particle ids (i < j), shape (B, 2), and the
        stiffness latch of each (level + 1 of a contact in progress, else 0); `ids[slot]`
        names each slot (call `collect` first for the state now)."""
        if not self.wet:
            return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
        table, count = self.rows.numpy(), np.minimum(self.counts.numpy(), self.capacity)
        rows = np.repeat(np.arange(self.n), count)
        entries = table[np.arange(table.shape[1])[None, :] < count[:, None]]
        pairs = np.stack([ids[rows], ids[entries & INDEX_MASK]], axis=1)
        keep = pairs[:, 0] < pairs[:, 1]
        order = np.lexsort((pairs[keep, 1], pairs[keep, 0]))
        return pairs[keep][order], (entries[keep] >> INDEX_BITS)[order].astype(np.int64)

    def bridge_count(self) -> int:
        """Bridges now (a host read of the per-particle counts)."""
        return int(self.slots.bridges_now.numpy().sum()) // 2 if self.wet else 0
