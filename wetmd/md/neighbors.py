"""The neighbour list on the device, host side: the cell grid, the Verlet list with the
list of particles that have neighbours, the rebuild plan and the reorder of the particles
by cell; the launcher of the kernels in `wetmd.kernels.neighbors`.

A rebuild is all device work (`rebuild_on_device`): `plan_rebuild` clears the request
flag that the drift set, counts the rebuild and decides the reorder (every
`SORT_INTERVAL`-th rebuild, or when forced); the list slots' bridge state goes into the
bridge table, the positions are wrapped into the box (only here: the list's slots keep
each pair's periodic image until the next rebuild), the reorder runs under
``wp.capture_if``, then the cell grid and the list are rebuilt and the new slots take their
bridge state from the table. Inside a captured graph nothing here reads the device from
the host.
"""

from __future__ import annotations

import numpy as np


class NeighborList:
    """Verlet list of one engine's particles.

    Args:
        wp: the Warp module. kernels: the feature set's `Kernels`. model: the `MDModel`.
        device: Warp device. params: the launch parameters. particles: the engine's
            `Particles` struct (`wetmd.kernels.buffers`): what a reorder moves.
        bridges: the `BridgeTable`: the list's slots carry its state between rebuilds.
        flags: the engine's error flags (overflow, lost bridges).

    ``rows`` is the `Rows` struct of the list's arrays (`wetmd.kernels.buffers`).
    """

    def __init__(self, wp, kernels, model, device, params, particles, bridges, flags):
        from ..kernels.buffers import buffer_structs, empty_like, filled

        self.wp, self.kernels, self.model, self.device, self.params = wp, kernels, model, device, params
        self.particles, self.bridges, self.flags = particles, bridges, flags
        self.on_reorder = []  # callables of the new slots of the old (``inverse``): lists that name particles
        self.n = n = len(particles.x)
        self.particles_struct = buffer_structs(model.precision).particles
        width = model.max_neighbors
        self.rows = filled(
            buffer_structs(model.precision).rows, neighbors=wp.zeros((n, width), dtype=wp.int32, device=device),
            neighbor_count=wp.zeros(n, dtype=wp.int32, device=device),
            latches=wp.zeros((n, width) if model.wet else (1, 1), dtype=wp.int32, device=device),  # wet gases only
            active=wp.zeros(n, dtype=wp.int32, device=device), active_count=wp.zeros(1, dtype=wp.int32, device=device),
            reach_count=wp.zeros(n, dtype=wp.int32, device=device), x_ref=wp.zeros_like(particles.x))
        self.rebuild_flag = wp.zeros(1, dtype=wp.int32, device=device)  # set by the drift
        self.counters = wp.zeros(2, dtype=wp.int32, device=device)  # rebuilds, rebuilds since the last reorder
        self.sort_due = wp.zeros(1, dtype=wp.int32, device=device)
        if model.spatial_sort:
            self._spare = empty_like(self.particles_struct, particles, wp)
            self._keys = wp.empty(2 * n, dtype=wp.int64, device=device)  # the radix sort's scratch: 2 n
            self._order = wp.empty(2 * n, dtype=wp.int32, device=device)
            self._inverse = wp.empty(n, dtype=wp.int32, device=device)
        self._cells = wp.empty(2 * n, dtype=wp.int32, device=device)  # the radix sort's keys and scratch: 2 n
        self._cell_ids = wp.empty(2 * n, dtype=wp.int32, device=device)  # the particles in cell order
        self._cell_start = wp.empty(model.grid_dim**3 + 1, dtype=wp.int32, device=device)

    def record_build(self) -> None:
        """Record the list launch (packing its arguments costs more than a small kernel)."""
        self._build = self.wp.launch(self.kernels.build_neighbors, self.n, inputs=[
            self._cell_ids, self._cell_start, self.particles.x, self.rows, self.bridges.slots, self.flags, self.params,
        ], device=self.device, record_cmd=True)

    def rebuild_on_device(self, forced: bool = False, collect: bool = True) -> None:
        """Plan (count, decide the reorder), collect the bridges into the table (unless it
        holds them already: `collect` False, at the first build), wrap, reorder if due (or
        `forced`), rebuild grid and list."""
        wp = self.wp
        wp.launch(self.kernels.plan_rebuild, 1, inputs=[self.rebuild_flag, self.counters, self.sort_due,
                                                        int(forced), int(self.model.spatial_sort)], device=self.device)
        if collect:
            self.bridges.collect(self.rows, self.flags)
        wp.launch(self.kernels.wrap, self.n, inputs=[self.particles.x, self.particles.image, self.params],
                  device=self.device)
        if self.model.spatial_sort:
            wp.capture_if(self.sort_due, on_true=self._reorder)
        self._bin()
        self.rows.active_count.zero_()
        self._build.launch()

    def _bin(self) -> None:
        """The cell grid of the positions: each particle's cell, the particles sorted by it
        (stable: slot order within a cell), each cell's first place."""
        wp, k, n, device = self.wp, self.kernels, self.n, self.device
        wp.launch(k.bin_cells, n, inputs=[self.particles.x, self._cells, self._cell_ids, self.params], device=device)
        wp.utils.radix_sort_pairs(self._cells, self._cell_ids, n)
        wp.launch(k.mark_cells, n + 1, inputs=[self._cells, self._cell_start, n], device=device)

    def _reorder(self) -> None:
        """Reorder the particles by (cell, id); bridge partners are renamed to their new slots.

        The permuted arrays are copied back into place, so that recorded launches and
        captured graphs stay valid.
        """
        wp, k, n, device = self.wp, self.kernels, self.n, self.device
        particles = self.particles
        wp.launch(k.sort_keys, n, inputs=[particles.x, particles.ids, n, self._keys, self._order, self.params],
                  device=device)
        wp.utils.radix_sort_pairs(self._keys, self._order, n)
        wp.launch(k.invert, n, inputs=[self._order, self._inverse], device=device)
        wp.launch(k.permute, n, inputs=[self._order, particles, self._spare], device=device)
        for name in self.particles_struct.vars:
            wp.copy(getattr(particles, name), getattr(self._spare, name))
        self.bridges.remap(self._order, self._inverse)
        for rename in self.on_reorder:
            rename(self._inverse)

    @property
    def rebuilds(self) -> int:
        """List rebuilds so far (a device counter: a host read)."""
        from ..kernels.md import REBUILDS

        return int(self.counters.numpy()[REBUILDS])

    @rebuilds.setter
    def rebuilds(self, count: int) -> None:
        from ..kernels.md import REBUILDS

        counters = self.counters.numpy()
        counters[REBUILDS] = count
        self.counters.assign(counters)

    @property
    def n_active(self) -> int:
        """Particles with a non-empty list since the last rebuild (a host read)."""
        return int(self.rows.active_count.numpy()[0])

    def lists(self) -> tuple[np.ndarray, np.ndarray]:
        """(partners' slots per list slot, shape (N, max_neighbors); counts, shape (N,)) on
        the host (the pairs' images stripped: `wetmd.kernels.geometry`)."""
        from ..kernels.geometry import INDEX_MASK

        return self.rows.neighbors.numpy() & INDEX_MASK, self.rows.neighbor_count.numpy()
