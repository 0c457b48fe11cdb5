"""The neighbour list on the device: the rebuild plan, the wrap of the positions into the
box, the cell grid, the Verlet list (each slot with its pair's periodic image and bridge
state) and the list of particles that have neighbours, and the reorder of the particles by
cell (keys, the inverse permutation, the permuted arrays). Launched by
`wetmd.md.neighbors.NeighborList`.

The cell grid: each particle's cell, the particles sorted by it (a stable radix sort, so
each cell holds its particles in slot order) and each cell's first place in that order
(`bin_cells`, `mark_cells`). A particle's search walks the cells its list radius touches
(z outermost, then y, then x), each x-run of cells adjacent in memory as one span of the
sorted particles. The cells, their hash (the periodic wrap of each index), the order of
the walk and the order within a cell are those of Warp's `wp.HashGrid` and its query,
so the lists come out slot for slot as the hash grid's did; the search costs less (a
span per run of cells, no modulo per cell: Warp's query took about 60 % of a dilute
gas's rebuild on the CPU)."""

from typing import NamedTuple

import warp as wp

from ..units import DIAMETER
from .buffers import buffer_structs
from .features import Features
from .flags import BRIDGE_LOST, NEIGHBOR_OVERFLOW
from .geometry import INDEX_BITS, INDEX_MASK
from .params import kernel_types

REBUILDS, SINCE_SORT = range(2)
"""Indices of the device counters: list rebuilds so far, rebuilds since the last reorder."""
SORT_INTERVAL = 10
"""List rebuilds between reorders: particles move < skin / 2 per rebuild, so the order
decays over many rebuilds, while a reorder costs about a rebuild."""


class NeighborKernels(NamedTuple):
    """The neighbour list's kernels of one feature set."""

    plan_rebuild: object
    wrap: object
    bin_cells: object
    mark_cells: object
    build_neighbors: object
    sort_keys: object
    invert: object
    permute: object


def neighbor_kernels(features: Features, module: str, minimum_image, pack_slot) -> NeighborKernels:
    """The `NeighborKernels` of one feature set, in Warp module `module`."""
    precision, PERIODIC_Z, WET = features.precision, features.periodic_z, features.wet
    T, V, P = kernel_types(features)
    PARTICLES, ROWS, BRIDGES = buffer_structs(precision)[:3]
    D = DIAMETER
    MODULE = module
    HALF = features.layout == "half"

    @wp.kernel(module=MODULE, enable_backward=False)
    def plan_rebuild(
        rebuild: wp.array(dtype=wp.int32), counters: wp.array(dtype=wp.int32), sort_due: wp.array(dtype=wp.int32),
        forced: int, sorting: int,
    ):
        """One thread, before a list rebuild: clear the request, count the rebuild, and set
        `sort_due` if the particles are to be reordered first (at every SORT_INTERVAL-th
        rebuild, or when `forced`; never unless `sorting`)."""
        rebuild[0] = 0
        due = int(0)
        if sorting != 0 and (forced != 0 or counters[SINCE_SORT] >= SORT_INTERVAL):
            due = 1
            counters[SINCE_SORT] = 0
        sort_due[0] = due
        counters[SINCE_SORT] = counters[SINCE_SORT] + 1
        counters[REBUILDS] = counters[REBUILDS] + 1

    @wp.kernel(module=MODULE, enable_backward=False)
    def wrap(x: wp.array(dtype=V), image: wp.array(dtype=wp.vec3i), p: P):
        """Fold the positions into [0, L) on the periodic axes, counting the images (at a
        rebuild: between rebuilds particles move less than the list radius)."""
        i = wp.tid()
        xi = x[i]
        img = image[i]
        for k in range(wp.static(3 if PERIODIC_Z else 2)):
            if xi[k] >= p.length:
                xi[k] = xi[k] - p.length
                img[k] = img[k] + 1
            elif xi[k] < T(0.0):
                xi[k] = xi[k] + p.length
                img[k] = img[k] - 1
        x[i] = xi
        image[i] = img

    @wp.func
    def cell_coordinate(position: T, p: P):
        """The cell index along one axis of a coordinate [d], before the wrap (the hash
        grid's floor(x / width), by its reciprocal)."""
        return int(wp.floor(position * p.cell_width_inv))

    @wp.func
    def wrapped(c: int, dim: int):
        """Cell index `c` wrapped into [0, dim) (the hash grid's c mod dim; a search
        reaches at most one box edge beyond the box)."""
        out = c
        if c < -dim or c >= 2 * dim:
            out = c % dim
        if out < 0:
            out += dim
        elif out >= dim:
            out -= dim
        return out

    @wp.kernel(module=MODULE, enable_backward=False)
    def bin_cells(x: wp.array(dtype=V), cells: wp.array(dtype=wp.int32), ids: wp.array(dtype=wp.int32), p: P):
        """cells[i] = the cell of particle i (z slowest, x fastest); ids[i] = i: the keys
        and values of the radix sort."""
        i = wp.tid()
        xi = x[i]
        dim = p.grid_dim
        cx = wrapped(cell_coordinate(xi[0], p), dim)
        cy = wrapped(cell_coordinate(xi[1], p), dim)
        cz = wrapped(cell_coordinate(xi[2], p), dim)
        cells[i] = (cz * dim + cy) * dim + cx
        ids[i] = i

    @wp.kernel(module=MODULE, enable_backward=False)
    def mark_cells(cells: wp.array(dtype=wp.int32), cell_start: wp.array(dtype=wp.int32), n: int):
        """cell_start[c] = the first place in the sorted order whose cell is >= c, for every
        cell c, and cell_start[cells] = n (cells: the grid's count): thread k (of n + 1)
        marks the cells after the one before place k, up to its own."""
        k = wp.tid()
        low = int(-1)
        if k > 0:
            low = cells[k - 1]
        high = cell_start.shape[0] - 1
        if k < n:
            high = cells[k]
        for c in range(low + 1, high + 1):
            cell_start[c] = k

    @wp.func
    def search_end(start: int, end: int, dim: int):
        """The last cell a search visits along one axis: never the same cell twice (the
        hash grid's query bound)."""
        return wp.min(end, start + dim - 1)

    @wp.func
    def run_length(x: int, x_end: int, first: int, dim: int):
        """Cells from `x` (wrapped: `first`) on to `x_end` that lie next to each other in
        memory (no wrap between them)."""
        run = int(1)
        while x + run <= x_end and wrapped(x + run, dim) == first + run:
            run += 1
        return run

    @wp.func
    def candidate(i: int, j: int, xi: V, count: int, total: int, found: int, partners: int, x: wp.array(dtype=V),
                  rows: ROWS, bridges: BRIDGES, p: P):
        """Particle j met in i's search: within the list radius it counts (`total`) and,
        kept (the half layout: j > i) and within the row's capacity, takes row i's slot
        `count`, moved to the end of the bridged block (`found` of them) where the bridge
        table holds the pair. Returns (count, total, found)."""
        neighbors, latches = rows.neighbors, rows.latches
        bridge_rows = bridges.table
        if j != i:
            raw = x[j] - xi
            dr = minimum_image(raw, p.length)
            if wp.dot(dr, dr) < p.list_radius_sq:
                total += 1
                keep = bool(True)
                if wp.static(HALF):
                    keep = j > i
                if keep:
                    if count < p.max_neighbors:
                        slot = pack_slot(j, raw, p.length)
                        neighbors[i, count] = slot
                        if wp.static(WET):
                            bond = int(0)
                            latch = int(0)
                            for b in range(partners):
                                entry = bridge_rows[i, b]
                                if (entry & INDEX_MASK) == j:
                                    bond = 1
                                    latch = entry >> INDEX_BITS
                            if wp.dot(dr, dr) >= T(D * D):  # cores apart: no contact to keep a latch
                                latch = 0
                            latches[i, count] = 0
                            if bond == 1:  # to the end of the bridged block
                                neighbors[i, count] = neighbors[i, found]
                                latches[i, count] = latches[i, found]
                                neighbors[i, found] = slot
                                latches[i, found] = latch
                            found += bond
                    count += 1
        return count, total, found

    @wp.kernel(module=MODULE, enable_backward=False)
    def build_neighbors(cell_ids: wp.array(dtype=wp.int32), cell_start: wp.array(dtype=wp.int32),
                        x: wp.array(dtype=V), rows: ROWS, bridges: BRIDGES, flags: wp.array(dtype=wp.int32), p: P):
        """Verlet list from the cell grid (`bin_cells`, `mark_cells`): every j != i within
        the list radius (minimum image), met in `candidate` — with the half layout only
        j > i — each slot holding j with the image of the pair
        (`pack_slot`; positions just wrapped); the pairs bridged in the bridge table first
        (``bridged_slots[i]`` of them, the order the force kernel keeps), each with the
        stiffness latch its table entry carries (`wetmd.kernels.bridges`), the others with none.

        Particles with a non-empty list are appended to `active`, the only ones the force
        kernel visits until the next rebuild; the others are in free flight: no force, no
        energy, no bridge (a bridge partner is always within the list radius: a partner
        of the table not found here is counted as lost).
        """
        bridge_rows, bridge_count = bridges.table, bridges.table_count
        i = wp.tid()
        xi = x[i]
        count = int(0)
        total = int(0)
        found = int(0)
        partners = int(0)
        expected = int(0)
        if wp.static(WET):
            partners = wp.min(bridge_count[i], p.max_bridges)
            if wp.static(HALF):
                for b in range(partners):
                    if (bridge_rows[i, b] & INDEX_MASK) > i:
                        expected += 1
            else:
                expected = partners
        dim = p.grid_dim
        radius = p.list_radius
        x_start = cell_coordinate(xi[0] - radius, p)
        y_start = cell_coordinate(xi[1] - radius, p)
        z_start = cell_coordinate(xi[2] - radius, p)
        x_end = search_end(x_start, cell_coordinate(xi[0] + radius, p), dim)
        y_end = search_end(y_start, cell_coordinate(xi[1] + radius, p), dim)
        z_end = search_end(z_start, cell_coordinate(xi[2] + radius, p), dim)
        for cz in range(z_start, z_end + 1):
            for cy in range(y_start, y_end + 1):
                row = (wrapped(cz, dim) * dim + wrapped(cy, dim)) * dim
                cx = x_start
                while cx <= x_end:
                    first = wrapped(cx, dim)
                    run = run_length(cx, x_end, first, dim)
                    for place in range(cell_start[row + first], cell_start[row + first + run]):
                        j = cell_ids[place]
                        count, total, found = candidate(i, j, xi, count, total, found, partners, x, rows, bridges,
                                                        p)
                    cx += run
        if total > p.max_neighbors:  # all neighbours, in either layout: a scene that runs on the CPU runs on CUDA
            wp.atomic_max(flags, NEIGHBOR_OVERFLOW, total)
        rows.neighbor_count[i] = wp.min(count, p.max_neighbors)
        rows.x_ref[i] = xi
        if wp.static(WET):
            if found < expected:
                wp.atomic_add(flags, BRIDGE_LOST, expected - found)
            bridges.bridges_now[i] = found
            bridges.bridged_slots[i] = found
        rows.reach_count[i] = total
        if total > 0:
            rows.active[wp.atomic_add(rows.active_count, 0, 1)] = i

    @wp.kernel(module=MODULE, enable_backward=False)
    def sort_keys(
        x: wp.array(dtype=V), ids: wp.array(dtype=wp.int32), n: wp.int64,
        keys: wp.array(dtype=wp.int64), slots: wp.array(dtype=wp.int32), p: P,
    ):
        """keys[i] = cell(x[i]) * n + ids[i] (the sort cells, row-major, z fastest; ties by
        particle id)."""
        i = wp.tid()
        cell = wp.int64(0)
        for k in range(3):
            c = wp.clamp(wp.int32(wp.floor(x[i][k] / p.sort_cell_width)), wp.int32(0),
                         wp.int32(p.sort_grid_dim - 1))
            cell = cell * wp.int64(p.sort_grid_dim) + wp.int64(c)
        keys[i] = cell * n + wp.int64(ids[i])
        slots[i] = i

    @wp.kernel(module=MODULE, enable_backward=False)
    def invert(order: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32)):
        """inverse[order[k]] = k: the new slot of the particle in old slot order[k]."""
        k = wp.tid()
        inverse[order[k]] = k

    @wp.kernel(module=MODULE, enable_backward=False)
    def permute(order: wp.array(dtype=wp.int32), particles: PARTICLES, out: PARTICLES):
        """Slot k of ``out`` takes the particle in slot order[k]."""
        k = wp.tid()
        i = order[k]
        out.x[k] = particles.x[i]
        out.v[k] = particles.v[i]
        out.f[k] = particles.f[i]
        out.image[k] = particles.image[i]
        out.ruptures[k] = particles.ruptures[i]
        out.overlap[k] = particles.overlap[i]
        out.ids[k] = particles.ids[i]
        out.shift[k] = particles.shift[i]

    return NeighborKernels(plan_rebuild, wrap, bin_cells, mark_cells, build_neighbors, sort_keys, invert, permute)
