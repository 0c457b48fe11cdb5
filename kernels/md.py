"""Warp kernels of the MD engine, built per scene variant by `build_kernels`.

Three layers (as in Newton's and jax-md's soft-sphere code): `@wp.func` force laws
on scalars, `@wp.kernel` loops over particles and their neighbours, and the host
launcher `wetmd.md.engine.MDEngine`, the only caller.

Everything a scene fixes (precision, film model, force law, core law, walls, dry or
wet, the force constants) is baked in at compile time: branches a scene does not
use are removed by ``wp.static`` and each variant is one Warp module (named by a digest of its spec, so Warp's disk
cache finds it again in the next process), built once per
process and cached on disk by Warp. The time step is the only float argument.

Each thread writes only its own particle's rows (deterministic; the one atomic, the
append to the list of particles with neighbours, orders that list and changes no
result). A pair's bridge decision depends only on its distance, computed identically by both
particles (the minimum-image displacement is odd in (i, j)), so the two rows of a
bridge always agree.

Error flags (an int32 array, host-checked; kernels cannot raise):
``flags[REBUILD]`` set when some particle moved more than half the skin,
``flags[NEIGHBOR_OVERFLOW]`` / ``flags[BRIDGE_OVERFLOW]`` hold the largest count asked
for when a table is full, ``flags[BRIDGE_LOST]`` counts bridge rows (two per bridge)
whose partner left the neighbour list unseen (never, while the skin criterion holds).
"""


import hashlib
import math
from dataclasses import dataclass
from functools import lru_cache

import warp as wp

from ..scene import DIAMETER, MASS, Scene
from .laws import WILLETT_A, WILLETT_B, WILLETT_Q, bridge_constants, willett_length

REBUILD, NEIGHBOR_OVERFLOW, BRIDGE_OVERFLOW, BRIDGE_LOST = range(4)
FLAG_COUNT = 4


@dataclass(frozen=True)
class KernelSpec:
    """Everything the generated code depends on, apart from the time step."""

    precision: str
    periodic_z: bool
    wet: bool
    force_law: str
    core: str
    length: float
    stiffness: float
    rupture_distance: float
    formation_distance: float
    shell_width: float
    phi_formation: float
    capillary_scale: float
    list_radius: float
    max_neighbors: int
    max_bridges: int
    spatial_sort: bool

    @classmethod
    def of(cls, scene: Scene) -> "KernelSpec":
        md = scene["md"]
        wet = scene.rupture_energy > 0
        phi_f, scale = bridge_constants(scene) if wet else (0.0, 0.0)
        reach = scene.rupture_distance if wet else DIAMETER
        return cls(
            precision=md["precision"], periodic_z=scene.periodic_z, wet=wet,
            force_law=md["force_law"], core=md["core"],
            length=scene.box_length, stiffness=md["stiffness"], rupture_distance=scene.rupture_distance,
            formation_distance=scene.formation_distance, shell_width=scene.shell_width,
            phi_formation=phi_f, capillary_scale=scale,
            list_radius=reach + md["skin"], max_neighbors=md["max_neighbors"], max_bridges=md["max_bridges"],
            spatial_sort=md["spatial_sort"],
        )

    @property
    def grid_dim(self) -> int:
        """Cells per edge of the hash grid: the largest count whose cells are >= the list radius."""
        return max(1, int(self.length // self.list_radius))

    @property
    def scalar(self):
        return wp.float64 if self.precision == "float64" else wp.float32

    @property
    def vector(self):
        return wp.vec3d if self.precision == "float64" else wp.vec3f


@dataclass(frozen=True)
class Kernels:
    """The kernels of one variant."""

    kick_drift: object
    kick: object
    build_neighbors: object
    forces: object
    sort_keys: object
    invert: object
    permute: object
    remap_bridges: object


@lru_cache(maxsize=None)
def build_kernels(spec: KernelSpec) -> Kernels:
    """Generate the kernels of `spec` (once per process and spec)."""
    T = spec.scalar
    V = spec.vector
    L = spec.length
    PERIODIC_Z = spec.periodic_z
    WET = spec.wet
    LAW = spec.force_law
    HERTZ = spec.core == "hertz"
    K = spec.stiffness
    D = DIAMETER
    DC = spec.rupture_distance
    RF = spec.formation_distance
    W = spec.shell_width
    SHELL_START = DC - W
    PHI_F = spec.phi_formation
    SCALE = spec.capillary_scale
    LAM = willett_length(DC) if LAW == "willett" else 1.0
    WA, WB, WQ = WILLETT_A, WILLETT_B, WILLETT_Q
    R_LIST = spec.list_radius
    MAX_NB = spec.max_neighbors
    MAX_BR = spec.max_bridges
    LOW = D / 2.0
    HIGH = L - D / 2.0
    INV_MASS = 1.0 / MASS
    PI = math.pi
    MODULE = "wetmd_md_" + hashlib.sha1(repr(spec).encode()).hexdigest()[:16]
    # arithmetic on constants is done here, in Python: Warp types bare float literals
    # and closure floats differently
    TWO_PI, FOUR_PI = 2.0 * PI, 4.0 * PI
    HALF_K, TWO_FIFTHS_K = 0.5 * K, 0.4 * K
    WILLETT_SCALE, WILLETT_SLOPE, WILLETT_OFFSET = LAM * 2.0 / WQ, 2.0 * WB, math.atan(WA / WQ)
    HALF_DT_OVER_M = 0.5 * INV_MASS
    TWO_LOW, TWO_HIGH = 2.0 * LOW, 2.0 * HIGH
    REBUILD_SQ = (0.5 * (R_LIST - (DC if WET else D))) ** 2
    R_LIST_SQ = R_LIST * R_LIST
    DIM = spec.grid_dim
    CELL = L / DIM
    LAST_CELL = DIM - 1

    @wp.func
    def minimum_image(delta: V):
        out = delta
        out[0] = delta[0] - T(L) * wp.round(delta[0] / T(L))
        out[1] = delta[1] - T(L) * wp.round(delta[1] / T(L))
        if wp.static(PERIODIC_Z):
            out[2] = delta[2] - T(L) * wp.round(delta[2] / T(L))
        return out

    @wp.func
    def core_force(r: T):
        """Repulsive core: (|F| along the line of centres, U) for r < d."""
        delta = wp.max(T(D) - r, T(0.0))
        if wp.static(HERTZ):
            root = wp.sqrt(delta)
            return wp.vector(T(K) * delta * root, T(TWO_FIFTHS_K) * delta * delta * root)
        return wp.vector(T(K) * delta, T(HALF_K) * delta * delta)

    @wp.func
    def cumulative(r: T):
        """Phi(r): the law's cumulative profile, r clamped to [r_f, d_c] (see laws.py)."""
        rc = wp.clamp(r, T(RF), T(DC))
        if wp.static(LAW == "shell"):
            x = wp.max((rc - T(SHELL_START)) / T(W), T(0.0))
            return T(W) * (T(0.5) * x - wp.sin(T(TWO_PI) * x) / T(FOUR_PI))
        elif wp.static(LAW == "constant"):
            return rc - T(D)
        else:
            s = (rc - T(D)) / T(LAM)
            return T(WILLETT_SCALE) * (
                wp.atan((T(WILLETT_SLOPE) * s + T(WA)) / T(WQ)) - T(WILLETT_OFFSET)
            )

    @wp.func
    def profile(r: T):
        """f(r): the law's force profile, 0 outside [r_f, d_c]."""
        if r < T(RF) or r >= T(DC):
            return T(0.0)
        if wp.static(LAW == "shell"):
            if r <= T(SHELL_START):
                return T(0.0)
            sx = wp.sin(T(PI) * (r - T(SHELL_START)) / T(W))
            return sx * sx
        elif wp.static(LAW == "constant"):
            return T(1.0)
        else:
            s = (r - T(D)) / T(LAM)
            return T(1.0) / (T(1.0) + T(WA) * s + T(WB) * s * s)

    @wp.func
    def bridge_force(r: T):
        """Bridged pair: (attractive dU_b/dr, U_b) at distance r < d_c."""
        return wp.vector(T(SCALE) * profile(r), T(SCALE) * (cumulative(r) - T(PHI_F)))

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick_drift(
        x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), image: wp.array(dtype=wp.vec3i),
        x_ref: wp.array(dtype=V), dt: T, flags: wp.array(dtype=wp.int32),
    ):
        """v += F dt / 2m; x += v dt; elastic walls; wrap; flag a rebuild if moved > skin/2."""
        i = wp.tid()
        vi = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)
        xi = x[i] + vi * dt
        img = image[i]
        for k in range(wp.static(3 if PERIODIC_Z else 2)):
            if xi[k] >= T(L):
                xi[k] = xi[k] - T(L)
                img[k] = img[k] + 1
            elif xi[k] < T(0.0):
                xi[k] = xi[k] + T(L)
                img[k] = img[k] - 1
        if wp.static(not PERIODIC_Z):
            if xi[2] < T(LOW):
                xi[2] = T(TWO_LOW) - xi[2]
                vi[2] = -vi[2]
            elif xi[2] > T(HIGH):
                xi[2] = T(TWO_HIGH) - xi[2]
                vi[2] = -vi[2]
        x[i] = xi
        v[i] = vi
        image[i] = img
        moved = minimum_image(xi - x_ref[i])
        if wp.dot(moved, moved) > T(REBUILD_SQ):
            flags[REBUILD] = 1

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick(v: wp.array(dtype=V), f: wp.array(dtype=V), dt: T):
        """v += F dt / 2m (second half of velocity Verlet)."""
        i = wp.tid()
        v[i] = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)

    @wp.kernel(module=MODULE, enable_backward=False)
    def build_neighbors(
        grid: wp.uint64, x: wp.array(dtype=V), x_ref: wp.array(dtype=V),
        neighbors: wp.array2d(dtype=wp.int32), neighbor_count: wp.array(dtype=wp.int32),
        active: wp.array(dtype=wp.int32), active_count: wp.array(dtype=wp.int32),
        f: wp.array(dtype=V), potential: wp.array(dtype=T),
        bridge_count_in: wp.array(dtype=wp.int32), bridge_count_out: wp.array(dtype=wp.int32),
        flags: wp.array(dtype=wp.int32),
    ):
        """Full Verlet list: every j != i within the list radius (minimum image).

        Particles with a non-empty list are appended to `active`, the only ones the force
        kernel visits until the next rebuild; the others are in free flight: no force, no
        energy, no bridge (a bridge partner is always within the list radius).
        """
        i = wp.tid()
        xi = x[i]
        count = int(0)
        query = wp.hash_grid_query(grid, xi, T(R_LIST))
        j = int(0)
        while wp.hash_grid_query_next(query, j):
            if j != i:
                dr = minimum_image(x[j] - xi)
                if wp.dot(dr, dr) < T(R_LIST_SQ):
                    if count < MAX_NB:
                        neighbors[i, count] = j
                    count += 1
        if count > MAX_NB:
            wp.atomic_max(flags, NEIGHBOR_OVERFLOW, count)
        neighbor_count[i] = wp.min(count, MAX_NB)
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
        active: wp.array(dtype=wp.int32),
        x: wp.array(dtype=V), neighbors: wp.array2d(dtype=wp.int32), neighbor_count: wp.array(dtype=wp.int32),
        bridges_in: wp.array2d(dtype=wp.int32), bridge_count_in: wp.array(dtype=wp.int32),
        bridges_out: wp.array2d(dtype=wp.int32), bridge_count_out: wp.array(dtype=wp.int32),
        f: wp.array(dtype=V), potential: wp.array(dtype=T), ruptures: wp.array(dtype=wp.int64),
        overlap: wp.array(dtype=T), flags: wp.array(dtype=wp.int32),
    ):
        """Forces, potential energy (half per pair), bridge formation and rupture of particle
        i = active[tid] (launched over the particles with neighbours only).

        A bridge of (i, j) persists while r < d_c, ruptures at r >= d_c (counted by
        the smaller index; dE leaves U_b), and forms when an unbridged pair comes
        closer than the formation distance.
        """
        i = active[wp.tid()]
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
            dr = minimum_image(x[j] - xi)
            r = wp.length(dr)
            unit = dr / r
            pair = core_force(r)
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
                    if r < T(DC):
                        bridged = True
                    elif i < j:
                        ruptures[i] = ruptures[i] + wp.int64(1)
                elif r < T(RF):
                    bridged = True
                if bridged:
                    cap = bridge_force(r)
                    magnitude = magnitude + cap[0]
                    energy = energy + cap[1]
                    if new_count < MAX_BR:
                        bridges_out[i, new_count] = j
                    new_count += 1
            fi = fi + unit * magnitude
            ui = ui + T(0.5) * energy
        if wp.static(WET):
            if new_count > MAX_BR:
                wp.atomic_max(flags, BRIDGE_OVERFLOW, new_count)
            bridge_count_out[i] = wp.min(new_count, MAX_BR)
            if found < old_count:
                wp.atomic_add(flags, BRIDGE_LOST, old_count - found)
        f[i] = fi
        potential[i] = ui
        overlap[i] = worst

    @wp.kernel(module=MODULE, enable_backward=False)
    def sort_keys(
        x: wp.array(dtype=V), ids: wp.array(dtype=wp.int32), n: wp.int64,
        keys: wp.array(dtype=wp.int64), slots: wp.array(dtype=wp.int32),
    ):
        """keys[i] = cell(x[i]) * n + ids[i] (cells row-major, z fastest; ties by particle id)."""
        i = wp.tid()
        cell = wp.int64(0)
        for k in range(3):
            c = wp.clamp(wp.int32(wp.floor(x[i][k] / T(CELL))), wp.int32(0), wp.int32(LAST_CELL))
            cell = cell * wp.int64(DIM) + wp.int64(c)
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

    return Kernels(kick_drift, kick, build_neighbors, forces, sort_keys, invert, permute, remap_bridges)
