"""Velocity Verlet on the device: the two half kicks, the drift with walls, and the
rebuild request when a particle has moved half the skin since the last list build.
Positions are wrapped into the periodic box at the rebuilds (`wetmd.kernels.neighbors`),
not here: between rebuilds a particle may stand up to about half the skin outside it."""

import warp as wp

from ..units import MASS
from .features import Features
from .params import kernel_types


def integrator_kernels(features: Features, module: str):
    """(kick_drift, kick) of one feature set, in Warp module `module`."""
    precision, PERIODIC_Z, WET, LAW, core, layout = features  # a `Features`
    T, V, P = kernel_types(precision)
    MODULE = module
    HALF_DT_OVER_M = 0.5 / MASS
    WELL = WET and LAW == "well"

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick_drift(
        x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), x_ref: wp.array(dtype=V), dt: T,
        rebuild: wp.array(dtype=wp.int32), p: P,
    ):
        """v += F dt / 2m; x += v dt; elastic walls; flag a rebuild if moved > skin/2."""
        i = wp.tid()
        vi = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)
        xi = x[i] + vi * dt
        if wp.static(not PERIODIC_Z):
            if xi[2] < p.half_low:
                xi[2] = p.two_low - xi[2]
                vi[2] = -vi[2]
            elif xi[2] > p.high:
                xi[2] = p.two_high - xi[2]
                vi[2] = -vi[2]
        x[i] = xi
        v[i] = vi
        moved = xi - x_ref[i]
        if wp.dot(moved, moved) > p.rebuild_sq:
            rebuild[0] = 1

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick(v: wp.array(dtype=V), f: wp.array(dtype=V), dt: T, x: wp.array(dtype=V), impulse: wp.array(dtype=V),
             shift: wp.array(dtype=V)):
        """v += F dt / 2m (second half of velocity Verlet); with the well law also the
        step's impulses at d_c: v += impulse, x += shift, both then cleared
        (`wetmd.kernels.forces`)."""
        i = wp.tid()
        vi = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)
        if wp.static(WELL):
            vi = vi + impulse[i]
            x[i] = x[i] + shift[i]
            impulse[i] = V()
            shift[i] = V()
        v[i] = vi

    return kick_drift, kick
