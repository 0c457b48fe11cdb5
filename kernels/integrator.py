"""Velocity Verlet on the device: the two half kicks, the drift with walls, and the
rebuild request when a particle has moved half the skin since the last list build.
Positions are wrapped into the periodic box at the rebuilds (`wetmd.kernels.neighbors`),
not here: between rebuilds a particle may stand up to about half the skin outside it.

With the well law the step's events at d_c are found and applied before the drift, from
the velocities the first half kick will give (`wetmd.kernels.well_events`); `kick_drift`
then moves every particle that no candidate pair holds, and `drift_joined` the others, to
where the event-driven flight puts them, so that the step's forces are computed there."""

from dataclasses import dataclass
from typing import NamedTuple

import warp as wp

from ..units import MASS
from .bridge_laws import has_events
from .features import Features
from .params import kernel_types
from .well_events import bridges_func, well_struct


@dataclass(frozen=True)
class WellDrift:
    """The well law's drift of the particles its events moved, the clearing of their shifts, and
    the speed bounds outside a step."""

    drift_joined: object
    clear_shifts: object
    bound_speeds: object


class Integrator(NamedTuple):
    """The integrator's kernels of one feature set."""

    kick_drift: object
    kick: object
    well_drift: WellDrift | None


def integrator_kernels(features: Features, module: str) -> Integrator:
    """(kick_drift, kick, well_drift) of one feature set, in Warp module `module`; with the
    well law `kick_drift` leaves the particles of the step's candidate pairs to
    `WellDrift.drift_joined`, after the events (well_drift is None for the other laws). ``w`` is the well's event buffers
    (`wetmd.kernels.well_events.well_struct`), taken whole only by the kernels that run
    over the step's candidates; the per-particle kernels take its arrays (one-slot stubs
    for the other laws, unread)."""
    precision, PERIODIC_Z, WET = features.precision, features.periodic_z, features.wet
    T, V, P = kernel_types(features)
    W = well_struct(precision)
    BOUND_MARGIN = 1.0 + (1e-9 if precision == "float64" else 1e-5)
    MODULE = module
    HALF_DT_OVER_M = 0.5 / MASS
    AT_DC = has_events(features)  # the law acts by events at d_c (`wetmd.kernels.well_events`)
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
        rebuild: wp.array(dtype=wp.int32), p: P, label: wp.array(dtype=wp.int32), stride: int,
    ):
        """v += F dt / 2m; x += v dt; elastic walls; flag a rebuild if moved > skin/2. With the
        well law, the particles in the step's candidate pairs (``label`` >= 0) are left to
        `drift_joined`. A grid-stride loop (stride = the launch dimension: one thread per
        particle on CUDA, one for all on the CPU, whose threads each copy their arguments)."""
        i = wp.tid()
        while i < x.shape[0]:
            free = True
            if wp.static(AT_DC):
                free = label[i] < 0
            if free:
                vi = v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)
                store(x, v, x_ref, rebuild, i, x[i] + vi * dt, vi, p)
            i += stride

    @wp.func
    def bound_speed(vi: V, fi: V, dt: T):
        """Particle i's speed bound for the well's next drift: its speed after the next first
        half kick, |v + F dt / 2m|, the very value `wetmd.kernels.well_events` flies it with,
        raised by BOUND_MARGIN against rounding."""
        return wp.length(vi + fi * (T(HALF_DT_OVER_M) * dt)) * T(BOUND_MARGIN)

    bridges_of = bridges_func()

    @wp.kernel(module=MODULE, enable_backward=False)
    def kick(v: wp.array(dtype=V), f: wp.array(dtype=V), paid: wp.array(dtype=V), speed_bound: wp.array(dtype=T),
             fastest: wp.array(dtype=T), bridged_slots: wp.array(dtype=wp.int32), reverse_count: wp.array(dtype=wp.int32),
             active: wp.array(dtype=wp.int32), active_count: wp.array(dtype=wp.int32), dt: T, stride: int):
        """v += F dt / 2m: the second half of velocity Verlet; in a wet gas also the step's
        payments of missed work (``paid``, `wetmd.kernels.forces.payment_kernels`), then
        cleared. With the well law also the next drift's speed bounds (`bound_speed`) of
        the particles with bridges (`wetmd.kernels.well_events.bridges_func`: only they
        take part in events) and ``fastest``, their largest (one atomic per thread: a
        grid-stride loop, one thread on the CPU).

        Only the particles with neighbours (``active``, the force kernel's): the others
        carry no force (cleared at the rebuild that left them alone), no payment (paid to
        the pairs of the list) and no bridge, so their kick would add zeros (in the dilute
        gas four particles in five)."""
        k = wp.tid()
        largest = T(0.0)
        count = active_count[0]
        while k < count:
            i = active[k]
            fi = f[i]
            vi = v[i] + fi * (T(HALF_DT_OVER_M) * dt)
            if wp.static(PAYS):
                owed = paid[i]
                if wp.length_sq(owed) > T(0.0):
                    vi = vi + owed
                    paid[i] = V()
            v[i] = vi
            if wp.static(AT_DC):
                if bridges_of(bridged_slots, reverse_count, i) > 0:
                    bound = bound_speed(vi, fi, dt)
                    speed_bound[i] = bound
                    largest = wp.max(largest, bound)
            k += stride
        if wp.static(AT_DC):
            wp.atomic_max(fastest, 0, largest)

    if not AT_DC:
        return Integrator(kick_drift, kick, None)

    @wp.func
    def drift_one(x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), impulse: wp.array(dtype=V),
                  shift: wp.array(dtype=V), x_ref: wp.array(dtype=V), dt: T, rebuild: wp.array(dtype=wp.int32), p: P,
                  i: int):
        """Particle i's first half kick and drift after its events: v += F dt / 2m + impulse,
        x += v dt + shift (the flight with the old velocity up to each event and the new one
        after it), walls, rebuild flag; its impulse cleared."""
        vi = (v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)) + impulse[i]
        store(x, v, x_ref, rebuild, i, x[i] + vi * dt + shift[i], vi, p)
        impulse[i] = V()

    @wp.kernel(module=MODULE, enable_backward=False)
    def drift_joined(x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), w: W,
                     x_ref: wp.array(dtype=V), dt: T, rebuild: wp.array(dtype=wp.int32), p: P, stride: int):
        """The drift of the particles `kick_drift` left (those of the step's candidate pairs,
        `wetmd.kernels.well_events`): each once, by the entry that takes its label first (the
        same values whichever does), with its event clock and closure bounds cleared;
        ``fastest`` cleared for the closing kick to raise. ``shift`` stays for the force
        kernel (`clear_shifts` clears it after)."""
        e = wp.tid()
        if e == 0:
            w.fastest[0] = T(0.0)
        count = wp.min(w.pairs.count[0], w.pairs.i.shape[0])
        while e < count:
            for side in range(2):
                i = w.pairs.i[e]
                if side == 1:
                    i = w.pairs.j[e]
                if wp.atomic_exch(w.label, i, -1) >= 0:
                    drift_one(x, v, f, w.impulse, w.shift, x_ref, dt, rebuild, p, i)
                    w.clock[i] = T(0.0)
                    w.bound_now[i] = T(0.0)
                    w.bound_prev[i] = T(0.0)
            e += stride

    @wp.kernel(module=MODULE, enable_backward=False)
    def clear_shifts(w: W, stride: int):
        """The step's shifts cleared after the force kernel read them: those of the listed
        pairs' particles, the only ones an event moved (the force kernel's entries after the
        candidates are cleared too, at no harm)."""
        e = wp.tid()
        count = wp.min(w.pairs.count[0], w.pairs.i.shape[0])
        while e < count:
            w.shift[w.pairs.i[e]] = V()
            w.shift[w.pairs.j[e]] = V()
            e += stride

    @wp.kernel(module=MODULE, enable_backward=False)
    def bound_speeds(v: wp.array(dtype=V), f: wp.array(dtype=V), speed_bound: wp.array(dtype=T),
                     fastest: wp.array(dtype=T), bridged_slots: wp.array(dtype=wp.int32),
                     reverse_count: wp.array(dtype=wp.int32), active: wp.array(dtype=wp.int32),
                     active_count: wp.array(dtype=wp.int32), dt: T, stride: int):
        """The next drift's speed bounds of the particles with bridges from the velocities and
        forces now, outside a step (a read-out, a change of dt; ``fastest`` zeroed before
        it): among the particles with neighbours, as in `kick` (a grid-stride loop)."""
        k = wp.tid()
        largest = T(0.0)
        while k < active_count[0]:
            i = active[k]
            if bridges_of(bridged_slots, reverse_count, i) > 0:
                bound = bound_speed(v[i], f[i], dt)
                speed_bound[i] = bound
                largest = wp.max(largest, bound)
            k += stride
        wp.atomic_max(fastest, 0, largest)

    return Integrator(kick_drift, kick, WellDrift(drift_joined, clear_shifts, bound_speeds))
