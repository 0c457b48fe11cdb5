"""Pair forces on the device: the core and bridge force laws, and the force kernel that
also carries the bridge table from step to step (formation, persistence, rupture).

The same formulas in plain Python, the reference the tests hold these to, are in
`wetmd.kernels.laws`.
"""

import math

import warp as wp

from ..scene import DIAMETER
from .laws import WILLETT_A, WILLETT_B, WILLETT_Q
from .params import kernel_types

NEIGHBOR_OVERFLOW, BRIDGE_OVERFLOW, BRIDGE_LOST = range(3)
"""Indices of the error flags (see `wetmd.kernels.md`)."""


def forces_kernel(features: tuple, module: str, minimum_image):
    """The force kernel of one feature set, in Warp module `module`."""
    precision, PERIODIC_Z, WET, LAW, core = features
    T, V, P = kernel_types(precision)
    MODULE = module
    HERTZ = core == "hertz"
    D = DIAMETER
    WA, WB, WQ = WILLETT_A, WILLETT_B, WILLETT_Q
    PI = math.pi
    # arithmetic on constants is done here, in Python: Warp types bare float literals
    # and closure floats differently
    TWO_PI, FOUR_PI = 2.0 * PI, 4.0 * PI
    WILLETT_SLOPE, WILLETT_OFFSET = 2.0 * WB, math.atan(WA / WQ)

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

    return forces
