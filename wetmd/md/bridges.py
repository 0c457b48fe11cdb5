"""The bridge table on the device, host side: two buffers of partner rows, the load of an
initial state's pairs, the read-out, and the rename of partners after a reorder.

The kernels that write it are the force kernel (`wetmd.kernels.forces`: formation,
persistence, rupture; it reads one buffer and writes the other) and `remap_bridges`
(`wetmd.kernels.neighbors`), launched from here.
"""

from __future__ import annotations

import numpy as np

from ..state import normalise_pairs


class BridgeTable:
    """Bridged partners per slot, double-buffered: `parity` names the buffer that holds the
    current bridges; each force launch reads it and writes the other, then `flip`.

    Args:
        wp: the Warp module. kernels: the feature set's `Kernels`. device: Warp device.
        n: particles. capacity: ``md.max_bridges`` (a dry scene keeps a 1 x 1 stub).
    """

    def __init__(self, wp, kernels, device, n: int, capacity: int, wet: bool):
        self.wp, self.kernels, self.device = wp, kernels, device
        self.n, self.capacity, self.wet = n, capacity, wet
        shape = (n, capacity) if wet else (1, 1)
        self.rows = [wp.zeros(shape, dtype=wp.int32, device=device) for _ in range(2)]
        self.counts = [wp.zeros(shape[0], dtype=wp.int32, device=device) for _ in range(2)]
        self.parity = 0

    def load(self, pairs: np.ndarray) -> None:
        """Fill the current buffer with `pairs` (particle ids = slots: call before any reorder)."""
        pairs = normalise_pairs(pairs)
        if not len(pairs):
            return
        if not self.wet:
            raise ValueError("the initial state has bridges but capillary.rupture_energy = 0 (dry scene)")
        table = np.full((self.n, self.capacity), -1, dtype=np.int32)
        count = np.zeros(self.n, dtype=np.int32)
        for i, j in np.concatenate([pairs, pairs[:, ::-1]]):
            if count[i] == self.capacity:
                raise ValueError(
                    f"particle {i} has more than md.max_bridges = {self.capacity} bridges in the initial state; "
                    "raise md.max_bridges"
                )
            table[i, count[i]] = j
            count[i] += 1
        self.rows[self.parity].assign(table)
        self.counts[self.parity].assign(count)

    def flip(self) -> None:
        """After a force launch: the buffer it wrote is now the current one."""
        if self.wet:
            self.parity = 1 - self.parity

    def remap(self, order, inverse, parity: int) -> None:
        """Rename the partners of buffer `parity` after a reorder (slot k took old slot
        order[k]); the idle buffer is the scratch."""
        if not self.wet:
            return
        wp, rows, counts = self.wp, self.rows, self.counts
        wp.launch(self.kernels.remap_bridges, self.n,
                  inputs=[order, inverse, rows[parity], counts[parity], rows[1 - parity], counts[1 - parity]],
                  device=self.device)
        wp.copy(rows[parity], rows[1 - parity])
        wp.copy(counts[parity], counts[1 - parity])

    def pairs(self, ids: np.ndarray) -> np.ndarray:
        """The bridged pairs now, as particle ids (i < j), shape (B, 2); `ids[slot]` names each slot."""
        if not self.wet:
            return np.zeros((0, 2), dtype=np.int64)
        table, count = self.rows[self.parity].numpy(), self.counts[self.parity].numpy()
        rows = np.repeat(np.arange(self.n), count)
        cols = table[np.arange(table.shape[1])[None, :] < count[:, None]]
        pairs = np.stack([ids[rows], ids[cols]], axis=1)
        return pairs[pairs[:, 0] < pairs[:, 1]]

    def bridge_count(self) -> int:
        """Bridges now (a host read)."""
        return int(self.counts[self.parity].numpy().sum()) // 2 if self.wet else 0
