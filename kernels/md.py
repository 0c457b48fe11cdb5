"""Warp kernels of the MD engine, built per feature set by `build_kernels`.

Three layers (as in Newton's and jax-md's soft-sphere code): `@wp.func` force laws
on scalars, `@wp.kernel` loops over particles and their neighbours, and the host
launcher `wetmd.md.engine.MDEngine`, the only caller.

Only structure is compiled in (`wetmd.md.model.MDModel.features`: precision, walls or
periodic, wet or dry, force law, core law): branches a run does not use are
removed by ``wp.static`` and each feature set is one Warp module (named by a digest of
the features, so Warp's disk cache finds it again in the next process). Every float
(box edge, stiffness, d_c, shell width, the bridge constants, the list radius, the grid)
reaches the kernels at launch in one `params_struct` value, and the time step as an
argument: runs that differ in N, phi, d_c, dE, stiffness, dt or w compile nothing new,
and a parameter may change during a run.

Each thread writes only its own particle's rows (deterministic; the one atomic, the
append to the list of particles with neighbours, orders that list and changes no
result). A pair's bridge decision depends only on its distance, computed identically by both
particles (the minimum-image displacement is odd in (i, j)), so the two rows of a
bridge always agree.

Device-side decisions: ``rebuild[0]`` is set when some particle moved more than half
the skin (the list rebuild runs on it, on the device under ``wp.capture_if`` or after
one host read); `plan_rebuild` counts rebuilds and decides the reorder.

Error flags (an int32 array, host-checked at samples; kernels cannot raise):
``flags[NEIGHBOR_OVERFLOW]`` / ``flags[BRIDGE_OVERFLOW]`` hold the largest count asked
for when a table is full, ``flags[BRIDGE_LOST]`` counts bridge rows (two per bridge)
whose partner left the neighbour list unseen (never, while the skin criterion holds).
"""


import hashlib
import math
from dataclasses import dataclass
from functools import lru_cache

import warp as wp

from ..scene import DIAMETER, MASS
from .laws import WILLETT_A, WILLETT_B, WILLETT_Q

NEIGHBOR_OVERFLOW, BRIDGE_OVERFLOW, BRIDGE_LOST = range(3)
FLAG_COUNT = 3
REBUILDS, SINCE_SORT = range(2)
"""Indices of the device counters: list rebuilds so far, rebuilds since the last reorder."""
SORT_INTERVAL = 10
"""List rebuilds between reorders: particles move < skin / 2 per rebuild, so the order
decays over many rebuilds, while a reorder costs about a rebuild."""


def scalar_type(precision: str):
    """Warp's scalar of `precision` ('float64' or 'float32')."""
    return wp.float64 if precision == "float64" else wp.float32


def vector_type(precision: str):
    return wp.vec3d if precision == "float64" else wp.vec3f


@lru_cache(maxsize=None)
def params_struct(precision: str):
    """The `@wp.struct` of launch parameters in `precision` (one class per precision).

    Lengths [d], stiffness [dE/d^2], energies [dE]; `fill_params` fills it from a model.
    """
    T = scalar_type(precision)

    @wp.struct
    class Params:
        length: T                # box edge L
        half_low: T              # lowest centre z with walls, d/2 (and 2 * d/2 for the reflection)
        two_low: T
        high: T                  # highest centre z with walls, L - d/2
        two_high: T
        stiffness: T             # k
        half_stiffness: T        # k / 2
        two_fifths_stiffness: T  # 2 k / 5
        rupture_distance: T      # d_c
        formation_distance: T    # r_f
        shell_width: T           # w
        shell_start: T           # d_c - w
        phi_formation: T         # Phi(r_f)
        capillary_scale: T       # dE / (Phi(d_c) - Phi(r_f))
        contact_force: T         # the attraction at r = d, held while the cores overlap
        willett_length: T        # lambda
        willett_scale: T         # 2 lambda / q
        list_radius: T
        list_radius_sq: T
        rebuild_sq: T            # (skin / 2)^2
        cell_width: T
        grid_dim: int
        max_neighbors: int
        max_bridges: int

    return Params


def fill_params(model):
    """The `params_struct` value of a `wetmd.md.model.MDModel`."""
    from .laws import WILLETT_Q

    p = params_struct(model.precision)()
    low, high = 0.5 * DIAMETER, model.length - 0.5 * DIAMETER
    values = {
        "length": model.length, "half_low": low, "two_low": 2.0 * low, "high": high, "two_high": 2.0 * high,
        "stiffness": model.stiffness, "half_stiffness": 0.5 * model.stiffness,
        "two_fifths_stiffness": 0.4 * model.stiffness, "rupture_distance": model.rupture_distance,
        "formation_distance": model.formation_distance, "shell_width": model.shell_width,
        "shell_start": model.rupture_distance - model.shell_width, "phi_formation": model.phi_formation,
        "capillary_scale": model.capillary_scale, "contact_force": model.contact_force,
        "willett_length": model.willett_length,
        "willett_scale": model.willett_length * 2.0 / WILLETT_Q, "list_radius": model.list_radius,
        "list_radius_sq": model.list_radius * model.list_radius, "rebuild_sq": model.rebuild_distance ** 2,
        "cell_width": model.cell_width, "grid_dim": model.grid_dim, "max_neighbors": model.max_neighbors,
        "max_bridges": model.max_bridges,
    }
    for name, value in values.items():
        setattr(p, name, value)
    return p


@dataclass(frozen=True)
class Kernels:
    """The kernels of one variant."""

    kick_drift: object
    kick: object
    plan_rebuild: object
    build_neighbors: object
    forces: object
    sort_keys: object
    invert: object
    permute: object
    remap_bridges: object


@lru_cache(maxsize=None)
def build_kernels(features: tuple) -> Kernels:
    """Generate the kernels of one feature set (`MDModel.features`), once per process."""
    precision, PERIODIC_Z, WET, LAW, core = features
    T = scalar_type(precision)
    V = vector_type(precision)
    P = params_struct(precision)
    HERTZ = core == "hertz"
    D = DIAMETER
    WA, WB, WQ = WILLETT_A, WILLETT_B, WILLETT_Q
    INV_MASS = 1.0 / MASS
    PI = math.pi
    MODULE = "wetmd_md_" + hashlib.sha1(repr(features).encode()).hexdigest()[:16]
    # arithmetic on constants is done here, in Python: Warp types bare float literals
    # and closure floats differently
    TWO_PI, FOUR_PI = 2.0 * PI, 4.0 * PI
    WILLETT_SLOPE, WILLETT_OFFSET = 2.0 * WB, math.atan(WA / WQ)
    HALF_DT_OVER_M = 0.5 * INV_MASS

    @wp.func
    def minimum_image(delta: V, length: T):
        out = delta
        out[0] = delta[0] - length * wp.round(delta[0] / length)
        out[1] = delta[1] - length * wp.round(delta[1] / length)
        if wp.static(PERIODIC_Z):
            out[2] = delta[2] - length * wp.round(delta[2] / length)
        return out

    @wp.func
    def core_force(r: T, p: P):
        """Repulsive core: (|F| along the line of centres, U) for r < d."""
        delta = wp.max(T(D) - r, T(0.0))
        if wp.static(HERTZ):
            root = wp.sqrt(delta)
            return wp.vector(p.stiffness * delta * root, p.two_fifths_stiffness * delta * delta * root)
        return wp.vector(p.stiffness * delta, p.half_stiffness * delta * delta)

    @wp.func
    def cumulative(r: T, p: P):
        """Phi(r): the law's cumulative profile, r clamped to [r_f, d_c] (see laws.py)."""
        rc = wp.clamp(r, p.formation_distance, p.rupture_distance)
        if wp.static(LAW == "shell"):
            x = wp.max((rc - p.shell_start) / p.shell_width, T(0.0))
            return p.shell_width * (T(0.5) * x - wp.sin(T(TWO_PI) * x) / T(FOUR_PI))
        elif wp.static(LAW == "constant"):
            return rc - T(D)
        else:
            s = (rc - T(D)) / p.willett_length
            return p.willett_scale * (
                wp.atan((T(WILLETT_SLOPE) * s + T(WA)) / T(WQ)) - T(WILLETT_OFFSET)
            )

    @wp.func
    def profile(r: T, p: P):
        """f(r): the law's force profile on [r_f, d_c), held at its contact value below d; 0 elsewhere."""
        rc = wp.max(r, T(D))
        if rc < p.formation_distance or rc >= p.rupture_distance:
            return T(0.0)
        if wp.static(LAW == "shell"):
            if rc <= p.shell_start:
                return T(0.0)
            sx = wp.sin(T(PI) * (rc - p.shell_start) / p.shell_width)
            return sx * sx
        elif wp.static(LAW == "constant"):
            return T(1.0)
        else:
            s = (rc - T(D)) / p.willett_length
            return T(1.0) / (T(1.0) + T(WA) * s + T(WB) * s * s)

    @wp.func
    def bridge_force(r: T, p: P):
        """Bridged pair: (attractive dU_b/dr, U_b) at distance r < d_c; while the cores
        overlap the force is held at its contact value and U_b continues linearly."""
        inside = p.contact_force * wp.min(r - T(D), T(0.0))
        return wp.vector(p.capillary_scale * profile(r, p),
                         p.capillary_scale * (cumulative(r, p) - p.phi_formation) + inside)

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick_drift(
        x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), image: wp.array(dtype=wp.vec3i),
        x_ref: wp.array(dtype=V), dt: T, rebuild: wp.array(dtype=wp.int32), p: P,
    ):
        """v += F dt / 2m; x += v dt; elastic walls; wrap; flag a rebuild if moved > skin/2."""
        i = wp.tid()
        vi = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)
        xi = x[i] + vi * dt
        img = image[i]
        for k in range(wp.static(3 if PERIODIC_Z else 2)):
            if xi[k] >= p.length:
                xi[k] = xi[k] - p.length
                img[k] = img[k] + 1
            elif xi[k] < T(0.0):
                xi[k] = xi[k] + p.length
                img[k] = img[k] - 1
        if wp.static(not PERIODIC_Z):
            if xi[2] < p.half_low:
                xi[2] = p.two_low - xi[2]
                vi[2] = -vi[2]
            elif xi[2] > p.high:
                xi[2] = p.two_high - xi[2]
                vi[2] = -vi[2]
        x[i] = xi
        v[i] = vi
        image[i] = img
        moved = minimum_image(xi - x_ref[i], p.length)
        if wp.dot(moved, moved) > p.rebuild_sq:
            rebuild[0] = 1

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick(v: wp.array(dtype=V), f: wp.array(dtype=V), dt: T):
        """v += F dt / 2m (second half of velocity Verlet)."""
        i = wp.tid()
        v[i] = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)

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
    def build_neighbors(
        grid: wp.uint64, x: wp.array(dtype=V), x_ref: wp.array(dtype=V),
        neighbors: wp.array2d(dtype=wp.int32), neighbor_count: wp.array(dtype=wp.int32),
        active: wp.array(dtype=wp.int32), active_count: wp.array(dtype=wp.int32),
        f: wp.array(dtype=V), potential: wp.array(dtype=T),
        bridge_count_in: wp.array(dtype=wp.int32), bridge_count_out: wp.array(dtype=wp.int32),
        flags: wp.array(dtype=wp.int32), p: P,
    ):
        """Full Verlet list: every j != i within the list radius (minimum image).

        Particles with a non-empty list are appended to `active`, the only ones the force
        kernel visits until the next rebuild; the others are in free flight: no force, no
        energy, no bridge (a bridge partner is always within the list radius).
        """
        i = wp.tid()
        xi = x[i]
        count = int(0)
        query = wp.hash_grid_query(grid, xi, p.list_radius)
        j = int(0)
        while wp.hash_grid_query_next(query, j):
            if j != i:
                dr = minimum_image(x[j] - xi, p.length)
                if wp.dot(dr, dr) < p.list_radius_sq:
                    if count < p.max_neighbors:
                        neighbors[i, count] = j
                    count += 1
        if count > p.max_neighbors:
            wp.atomic_max(flags, NEIGHBOR_OVERFLOW, count)
        neighbor_count[i] = wp.min(count, p.max_neighbors)
        x_ref[i] = xi
        if count > 0:
            active[wp.atomic_add(active_count, 0, 1)] = i
        else:
            f[i] = V()
            potential[i] = T(0.0)
            if wp.static(WET):
                if bridge_count_in[i] > 0:
                    wp.atomic_add(flags, BRIDGE_LOST, bridge_count_in[i])
                bridge_count_out[i] = 0

    @wp.kernel(module=MODULE, enable_backward=False)
    def forces(
        active: wp.array(dtype=wp.int32), active_count: wp.array(dtype=wp.int32),
        x: wp.array(dtype=V), neighbors: wp.array2d(dtype=wp.int32), neighbor_count: wp.array(dtype=wp.int32),
        bridges_in: wp.array2d(dtype=wp.int32), bridge_count_in: wp.array(dtype=wp.int32),
        bridges_out: wp.array2d(dtype=wp.int32), bridge_count_out: wp.array(dtype=wp.int32),
        f: wp.array(dtype=V), potential: wp.array(dtype=T), ruptures: wp.array(dtype=wp.int64),
        overlap: wp.array(dtype=T), flags: wp.array(dtype=wp.int32), p: P, stride: int,
    ):
        """Forces, potential energy (half per pair), bridge formation and rupture of the
        particles with neighbours, i = active[k] for k < active_count[0]: thread t takes
        k = t, t + stride, ... (stride = the launch dimension), so the count need not be
        read on the host.

        A bridge of (i, j) persists while r < d_c, ruptures at r >= d_c (counted by
        the smaller index; dE leaves U_b), and forms when an unbridged pair comes
        closer than the formation distance.
        """
        k = wp.tid()
        count = active_count[0]
        while k < count:  # a grid-stride loop: one thread per particle on CUDA, one for all on the CPU
            i = active[k]
            xi = x[i]
            fi = V()
            ui = T(0.0)
            worst = overlap[i]
            old_count = int(0)
            if wp.static(WET):
                old_count = bridge_count_in[i]
            found = int(0)
            new_count = int(0)
            for n in range(neighbor_count[i]):
                j = neighbors[i, n]
                dr = minimum_image(x[j] - xi, p.length)
                r = wp.length(dr)
                unit = dr / r
                pair = core_force(r, p)
                magnitude = -pair[0]
                energy = pair[1]
                worst = wp.max(worst, T(D) - r)
                if wp.static(WET):
                    was = bool(False)
                    for b in range(old_count):
                        if bridges_in[i, b] == j:
                            was = True
                    if was:
                        found += 1
                    bridged = bool(False)
                    if was:
                        if r < p.rupture_distance:
                            bridged = True
                        elif i < j:
                            ruptures[i] = ruptures[i] + wp.int64(1)
                    elif r < p.formation_distance:
                        bridged = True
                    if bridged:
                        cap = bridge_force(r, p)
                        magnitude = magnitude + cap[0]
                        energy = energy + cap[1]
                        if new_count < p.max_bridges:
                            bridges_out[i, new_count] = j
                        new_count += 1
                fi = fi + unit * magnitude
                ui = ui + T(0.5) * energy
            if wp.static(WET):
                if new_count > p.max_bridges:
                    wp.atomic_max(flags, BRIDGE_OVERFLOW, new_count)
                bridge_count_out[i] = wp.min(new_count, p.max_bridges)
                if found < old_count:
                    wp.atomic_add(flags, BRIDGE_LOST, old_count - found)
            f[i] = fi
            potential[i] = ui
            overlap[i] = worst
            k += stride

    @wp.kernel(module=MODULE, enable_backward=False)
    def sort_keys(
        x: wp.array(dtype=V), ids: wp.array(dtype=wp.int32), n: wp.int64,
        keys: wp.array(dtype=wp.int64), slots: wp.array(dtype=wp.int32), p: P,
    ):
        """keys[i] = cell(x[i]) * n + ids[i] (cells row-major, z fastest; ties by particle id)."""
        i = wp.tid()
        cell = wp.int64(0)
        for k in range(3):
            c = wp.clamp(wp.int32(wp.floor(x[i][k] / p.cell_width)), wp.int32(0), wp.int32(p.grid_dim - 1))
            cell = cell * wp.int64(p.grid_dim) + wp.int64(c)
        keys[i] = cell * n + wp.int64(ids[i])
        slots[i] = i

    @wp.kernel(module=MODULE, enable_backward=False)
    def invert(order: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32)):
        """inverse[order[k]] = k: the new slot of the particle in old slot order[k]."""
        k = wp.tid()
        inverse[order[k]] = k

    @wp.kernel(module=MODULE, enable_backward=False)
    def permute(
        order: wp.array(dtype=wp.int32),
        x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), image: wp.array(dtype=wp.vec3i),
        ruptures: wp.array(dtype=wp.int64), overlap: wp.array(dtype=T), ids: wp.array(dtype=wp.int32),
        x_out: wp.array(dtype=V), v_out: wp.array(dtype=V), f_out: wp.array(dtype=V),
        image_out: wp.array(dtype=wp.vec3i), ruptures_out: wp.array(dtype=wp.int64),
        overlap_out: wp.array(dtype=T), ids_out: wp.array(dtype=wp.int32),
    ):
        """Slot k of the output takes the particle in slot order[k]."""
        k = wp.tid()
        i = order[k]
        x_out[k] = x[i]
        v_out[k] = v[i]
        f_out[k] = f[i]
        image_out[k] = image[i]
        ruptures_out[k] = ruptures[i]
        overlap_out[k] = overlap[i]
        ids_out[k] = ids[i]

    @wp.kernel(module=MODULE, enable_backward=False)
    def remap_bridges(
        order: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32),
        bridges: wp.array2d(dtype=wp.int32), bridge_count: wp.array(dtype=wp.int32),
        bridges_out: wp.array2d(dtype=wp.int32), bridge_count_out: wp.array(dtype=wp.int32),
    ):
        """The bridge rows of `permute`'s order, partners renamed to their new slots."""
        k = wp.tid()
        i = order[k]
        count = bridge_count[i]
        for b in range(count):
            bridges_out[k, b] = inverse[bridges[i, b]]
        bridge_count_out[k] = count

    return Kernels(kick_drift, kick, plan_rebuild, build_neighbors, forces, sort_keys, invert, permute, remap_bridges)
