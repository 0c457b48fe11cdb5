"""Velocity Verlet on the device: the two half kicks, the drift with walls, and the
rebuild request when a particle has moved half the skin since the last list build.
Positions are wrapped into the periodic box at the rebuilds (`wetmd.kernels.neighbors`),
not here: between rebuilds a particle may stand up to about half the skin outside it.

With the well law the step's events at d_c are found and applied before the drift, from
the velocities the first half kick will give (`wetmd.kernels.well_events`); its `drift`
makes that kick and carries each particle to where the event-driven flight puts it, so
that the step's forces are computed there."""

import warp as wp

from ..units import MASS
from .features import Features
from .params import kernel_types
from .well_events import well_struct


def integrator_kernels(features: Features, module: str):
    """(kick_drift, kick, drift, bound_speeds) of one feature set, in Warp module `module`;
    the well law's step makes its first half kick in `drift`, after its events (drift and
    bound_speeds are None for the other laws). ``w`` is the well's event buffers
    (`wetmd.kernels.well_events.well_struct`; one-slot stubs for the other laws, unread)."""
    precision, PERIODIC_Z, WET, LAW, core, layout = features  # a `Features`
    T, V, P = kernel_types(precision)
    W = well_struct(precision)
    MODULE = module
    HALF_DT_OVER_M = 0.5 / MASS
    WELL = WET and LAW == "well"
    PAYS = WET  # every wet law pays missed work, at its force jumps or its contacts (`wetmd.kernels.forces`)

    @wp.func
    def walls(xi: V, vi: V, p: P):
        """A drifted position and velocity after the elastic walls at z = d/2 and L - d/2."""
        z = xi[2]
        vz = vi[2]
        if wp.static(not PERIODIC_Z):
            if z < p.half_low:
                z = p.two_low - z
                vz = -vz
            elif z > p.high:
                z = p.two_high - z
                vz = -vz
        return V(xi[0], xi[1], z), V(vi[0], vi[1], vz)

    @wp.func
    def store(x: wp.array(dtype=V), v: wp.array(dtype=V), x_ref: wp.array(dtype=V), rebuild: wp.array(dtype=wp.int32),
              i: int, xi: V, vi: V, p: P):
        """Particle i's drifted state, walls applied; a rebuild flagged if it moved more
        than half the skin since the list build."""
        xw, vw = walls(xi, vi, p)
        x[i] = xw
        v[i] = vw
        moved = xw - x_ref[i]
        if wp.dot(moved, moved) > p.rebuild_sq:
            rebuild[0] = 1

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick_drift(
        x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), x_ref: wp.array(dtype=V), dt: T,
        rebuild: wp.array(dtype=wp.int32), p: P,
    ):
        """v += F dt / 2m; x += v dt; elastic walls; flag a rebuild if moved > skin/2."""
        i = wp.tid()
        vi = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)
        store(x, v, x_ref, rebuild, i, x[i] + vi * dt, vi, p)

    @wp.func
    def bound_speed(w: W, i: int, vi: V, fi: V, dt: T):
        """Particle i's speed bound for the well's next drift, |v| + |F| dt / 2m (at least the
        speed the next first half kick gives), as the closure's bounds too."""
        bound = wp.length(vi) + wp.length(fi) * (T(HALF_DT_OVER_M) * dt)
        w.speed_bound[i] = bound
        w.bound_now[i] = bound
        w.bound_prev[i] = bound

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick(v: wp.array(dtype=V), f: wp.array(dtype=V), paid: wp.array(dtype=V), w: W, dt: T):
        """v += F dt / 2m: the second half of velocity Verlet; in a wet gas also the step's
        payments of missed work (``paid``, `wetmd.kernels.forces.payment_kernels`), then
        cleared. With the well law also the speed bounds of the next drift (`bound_speed`)
        and the step's ``shift`` cleared (the force kernel has read it)."""
        i = wp.tid()
        fi = f[i]
        vi = v[i] + fi * (T(HALF_DT_OVER_M) * dt)
        if wp.static(PAYS):
            owed = paid[i]
            if wp.length_sq(owed) > T(0.0):
                vi = vi + owed
                paid[i] = V()
        v[i] = vi
        if wp.static(WELL):
            bound_speed(w, i, vi, fi, dt)
            w.shift[i] = V()

    if not WELL:
        return kick_drift, kick, None, None

    @wp.kernel(module=MODULE, enable_backward=False)
    def drift(x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), w: W, x_ref: wp.array(dtype=V),
              dt: T, rebuild: wp.array(dtype=wp.int32), p: P):
        """The first half kick and the drift after the well's events: v += F dt / 2m +
        impulse, x += v dt + shift (the flight with the old velocity up to each event and
        the new one after it); impulse, the event clock and the component label then
        cleared (``shift`` stays for the force kernel, which finds from it where a pair
        began the drift; the closing kick clears it); elastic walls; flag a rebuild if
        moved > skin/2."""
        i = wp.tid()
        vi = (v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)) + w.impulse[i]
        xi = x[i] + vi * dt + w.shift[i]
        w.impulse[i] = V()
        w.clock[i] = T(0.0)
        w.label[i] = -1
        store(x, v, x_ref, rebuild, i, xi, vi, p)

    @wp.kernel(module=MODULE, enable_backward=False)
    def bound_speeds(v: wp.array(dtype=V), f: wp.array(dtype=V), w: W, dt: T):
        """The speed bounds of the next drift from the velocities and forces now (a read-out,
        a reorder or a change of dt between the kick and the next step)."""
        i = wp.tid()
        bound_speed(w, i, v[i], f[i], dt)

    return kick_drift, kick, drift, bound_speeds
