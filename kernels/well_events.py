"""The square well's events at d_c inside a step: found, ordered in time and applied in
parallel, before the drift (`wetmd.kernels.integrator`: ``drift`` then carries each
particle to where the event-driven flight puts it).

The contract. Within a drift of length dt every particle flies straight with its
half-kicked velocity, ``v + f dt / 2m``. A bridged pair whose flight reaches d_c moving
apart has an event there: it ruptures if its normal relative speed v_n > (2 dE / mu)^(1/2)
(v_n' = (v_n^2 - 2 dE / mu)^(1/2): exactly dE taken from the normal motion, none from the
tangential) and is otherwise reflected (v_n' = -v_n). A step's events are taken in the
order of their times, each from the positions and velocities the earlier ones left, and
a pair that an earlier event sends to d_c within the step is an event of that step; a
particle may have any number of events. For force-free flights the outcome is the
event-driven model's to rounding, and it depends neither on the particles' numbering nor
on the order in which the threads fill the lists.

How. Each particle p keeps, for the drift, ``impulse`` (its velocity change so far),
``shift`` (minus the sum of each change times its event's time) and ``clock`` (the time of
its last event): from ``clock`` on, p is at x + (v + impulse) t + shift. A pair's next
crossing of d_c from max(clock_i, clock_j) on is the outward root of that straight line.

1. `list_candidates`: every bridged pair (once) whose own straight flight in the drift,
   with the half-kicked velocities, reaches d_c goes into the step's event list (the list
   the payments use too): a pair whose particles keep their velocities flies just that
   line. Rows are skipped by the particles' speed bounds (``speed_bound``: the half-kicked
   speed |v + f dt / 2m| with a margin against rounding, written by the closing kick): a
   particle's row whole where its farthest bridged pair (``far_sq``, written by the force
   kernel) stays inside d_c even at its bound plus the fastest particle's, a pair where
   the two bounds keep it inside.
2. The candidates are closed under what events can do (`join_labels` JOINS_PER_PASS
   times, `reset_energy`, `gather_energy`, `raise_bounds`, `list_more`, repeated while
   anything changes):
   events move kinetic energy only within a connected component of candidate pairs, so
   no particle of a component is faster in the drift than the root of the sum of its
   members' squared speed bounds; a bridged pair that this larger bound lets reach d_c
   joins the candidates, and the components are formed again; it is found from the
   members whose bound rose, through their bridged partners (their rows' bridged slots
   and, with the half list, the ``reverse`` partners the force kernel lists). Each
   component is labelled by one of its particles (``label``, -1 for a particle in no
   candidate).
3. Rounds (`reset_best`, `crossing_times`, `break_ties`, `break_codes`, `apply_events`),
   repeated while an event is pending: every candidate computes its next crossing within
   the drift; the earliest of each component is applied. No component holds two events of
   a round, no event outside a component can reach it within the drift, so every event is
   applied in time order of its own component. Ties in time are broken by the pair's
   midpoint in the box (quantised), then by the pair's particle ids, never by a slot or a
   thread.

Where a core force acts in the event's step the present second-order treatment stays:
the normal speed at the crossing is the half-kicked one carried from the step's middle to
s by the start-of-step forces (a pair they turn back before d_c has no event), and each
event is owed half . [(F_j - F_i)_now - (F_j - F_i)_end] s / 2 (``de``, ``dv`` of its
entry, summed over the pair's events; paid by `wetmd.kernels.forces.payment_kernels`).

Loops run on the device under ``wp.capture_while`` on ``loops`` (``GROWING``: the
candidates or their labels changed; ``PENDING``: a round found an event), so a step reads
nothing on the host. Every kernel over the list is a grid-stride loop.
"""

from dataclasses import dataclass
from functools import lru_cache

import warp as wp

from ..units import MASS
from .buffers import buffer_structs
from .features import Features
from .flags import BRIDGE_OVERFLOW
from .geometry import INDEX_MASK
from .params import kernel_types, scalar_type, vector_type

GROWING, CHANGED, PENDING, SCRATCH, RAISED = range(5)
"""Indices of the device flags ``loops``: the candidates or their labels changed in the
last closure pass (the closure loop's condition), the labels changed in the pass's last
propagation, an event is pending (the rounds' condition), a flag no one reads (the pass's
earlier propagations), and a bound was raised in this pass (else `list_more` has nothing
to find)."""
LOOP_FLAGS = 5
JOINS_PER_PASS = 3
"""Label propagations per closure pass: the last one's change decides whether the labels
were still moving (the pass then repeats)."""
EVENTS, ROUNDS, EMPTY_ROUNDS, PASSES, CANDIDATES = range(5)
"""Indices of the device tally ``tally`` (int64, summed over the steps since it was
cleared): events applied, rounds (each step with candidates ends on one that finds none:
``EMPTY_ROUNDS``, which is also the count of such steps), closure passes, candidates."""
TALLIES = 5
NEVER = 1e30
"""A candidate's crossing time [time] when it has none within the drift."""
NO_KEY_BITS = 62
"""A tie key larger than every real one: 2^62."""
TIE_BITS = 29
"""Quantisation of a pair's midpoint: 2^29 cells per box edge in the first tie key."""
TIE_CELLS = float(2**TIE_BITS)


@lru_cache(maxsize=None)
def well_struct(precision: str):
    """The `@wp.struct` of the well's event buffers in `precision`: per list entry (a
    candidate pair) and per particle. Filled once by the engine (`wetmd.md.engine`)."""
    T, V = scalar_type(precision), vector_type(precision)
    PAIRS = buffer_structs(precision).pairs

    @wp.struct
    class WellEvents:
        pairs: PAIRS                        # entries: the step's pairs owed work (i the smaller slot, j
                                            # its partner; ``de``, ``dv`` the work owed, `payment_kernels`)
        start: wp.array(dtype=V)            # entry: x_j - x_i at the drift's start [d]
        time: wp.array(dtype=T)             # entry: its next crossing this round [time into the drift]
        bridged: wp.array(dtype=wp.int32)   # entry: 1 while its bridge holds
        impulse: wp.array(dtype=V)          # particle: velocity change in the drift so far
        shift: wp.array(dtype=V)            # particle: -sum of change * event time [d]
        clock: wp.array(dtype=T)            # particle: its last event's time in the drift
        label: wp.array(dtype=wp.int32)     # particle: its component's label, -1 if in no candidate
        bound_prev: wp.array(dtype=T)       # particle: the closure bound of the last pass (0: none)
        bound_now: wp.array(dtype=T)        # particle: the closure bound now (0: none)
        energy: wp.array(dtype=T)           # component root: sum of its members' squared speed bounds
        best_time: wp.array(dtype=T)        # component root: earliest crossing this round
        best_tie: wp.array(dtype=wp.int64)  # component root: smallest midpoint key at that time
        best_code: wp.array(dtype=wp.int64)  # component root: smallest id code at that key
        speed_bound: wp.array(dtype=T)      # particle: its half-kicked speed |v + f dt / 2m|, with a margin
        fastest: wp.array(dtype=T)          # [0]: the largest speed bound of the drift (the closing kick's)
        far_sq: wp.array(dtype=T)           # particle: its row's largest squared bridged distance (force kernel)
        ids: wp.array(dtype=wp.int32)       # particle: its id (slot -> particle)
        bridged_slots: wp.array(dtype=wp.int32)  # particle: its row's bridged slots (the bridge table's)
        reverse: wp.array2d(dtype=wp.int32)  # particle j: its bridged partners k < j (half list: in row k)
        reverse_count: wp.array(dtype=wp.int32)  # particle: how many (the force kernel fills both)
        visited: wp.array(dtype=wp.int64)   # particle: the closure pass that last walked its bridges
        counted: wp.array(dtype=wp.int64)   # particle: the closure pass that last counted it into its energy
        epoch: wp.array(dtype=wp.int64)     # [0]: closure passes ever made (never cleared)
        loops: wp.array(dtype=wp.int32)     # GROWING, CHANGED, PENDING, SCRATCH, RAISED
        tally: wp.array(dtype=wp.int64)     # EVENTS, ROUNDS, EMPTY_ROUNDS, PASSES, CANDIDATES

    return WellEvents


@lru_cache(maxsize=None)
def bridges_func():
    """`bridges_of` as a `@wp.func`: particle i's bridges in the well law's steps, its row's
    bridged slots and, with the half list, the rows that hold it (the force kernel's
    ``reverse_count``; 0 with the full list). The kick's speed bounds and the closure count
    them so."""

    @wp.func
    def bridges_of(bridged_slots: wp.array(dtype=wp.int32), reverse_count: wp.array(dtype=wp.int32), i: int):
        return bridged_slots[i] + reverse_count[i]

    return bridges_of


@dataclass(frozen=True)
class WellKernels:
    """The well law's event kernels of one feature set, in the order a step runs them."""

    list_candidates: object
    join_labels: object
    reset_energy: object
    gather_energy: object
    raise_bounds: object
    list_more: object
    reset_best: object
    crossing_times: object
    break_ties: object
    break_codes: object
    apply_events: object

    def closure(self):
        """The closure pass after its label propagations (`join_labels`), in order."""
        return (self.reset_energy, self.gather_energy, self.raise_bounds, self.list_more)


def well_kernels(features: Features, module: str, minimum_image, slot_displacement, move_slot,
                 listed) -> WellKernels:
    """The well law's event kernels of `features`, in Warp module `module`; `listed` is the
    lists' bound with its overflow flag (`wetmd.kernels.forces.listed_func`)."""
    T, V, P = kernel_types(features)
    HALF = features.layout == "half"
    HALF_DT_OVER_M = 0.5 / MASS
    INV_M = 1.0 / MASS

    @wp.func
    def kicked(v: wp.array(dtype=V), f: wp.array(dtype=V), i: int, dt: T):
        """Particle i's velocity after the step's first half kick, as `drift` computes it."""
        return v[i] + f[i] * (T(HALF_DT_OVER_M) * dt)

    WellEvents = well_struct(features.precision)
    bridges_of = bridges_func()

    @wp.func
    def may_leave(r2: T, bound: T, dt: T, dc: T):
        """Whether a pair at squared distance r2 whose relative speed is at most `bound` can
        be at d_c within the drift (beyond d_c already: yes)."""
        reach = dc - bound * dt
        return not (r2 < dc * dc and reach > T(0.0) and r2 < reach * reach)

    REACH_MARGIN = 1.0 - (1e-9 if features.precision == "float64" else 1e-5)

    @wp.func
    def flies_out(start: V, vrel: V, dt: T, dc: T):
        """Whether the straight flight start + vrel t (0 <= t <= dt) of a pair reaches d_c
        (beyond it already: yes): a straight flight is farthest from the origin at one of its
        ends; d_c lowered by REACH_MARGIN against rounding."""
        end = start + vrel * dt
        reach = dc * T(REACH_MARGIN)
        return wp.dot(start, start) >= reach * reach or wp.dot(end, end) >= reach * reach

    @wp.func
    def listed_first(r2: T, bound: T, start: V, v: wp.array(dtype=V), f: wp.array(dtype=V), i: int, j: int, dt: T,
                     dc: T):
        """Whether `list_candidates` lists the bridged pair (i, j) at squared distance r2,
        x_j - x_i = `start`, with speed bounds summing to `bound`: its bounds let it reach
        d_c and its own straight flight with the half-kicked velocities does (those read only
        where the bounds pass). A pair whose particles keep their velocities (no event of
        their components) flies that straight line, so no other pair can have an event
        before the closure raises a bound."""
        if not may_leave(r2, bound, dt, dc):
            return False
        return flies_out(start, kicked(v, f, j, dt) - kicked(v, f, i, dt), dt, dc)

    @wp.func
    def join(w: WellEvents, i: int):
        """Particle i into the candidates' components, as a component of its own."""
        if w.label[i] < 0:
            w.label[i] = i

    @wp.func
    def append(w: WellEvents, i: int, j: int, dr: V):
        """Pair (i, j), x_j - x_i = dr, into the candidates; both loops to run."""
        e = wp.atomic_add(w.pairs.count, 0, 1)
        if e < w.pairs.i.shape[0]:
            w.pairs.i[e] = i
            w.pairs.j[e] = j
            w.start[e] = dr
            w.time[e] = T(NEVER)
            w.bridged[e] = 1
            w.pairs.de[e] = T(0.0)
            w.pairs.dv[e] = V()
        wp.atomic_add(w.tally, CANDIDATES, wp.int64(1))
        join(w, i)
        join(w, j)
        w.loops[GROWING] = 1
        w.loops[PENDING] = 1

    @wp.kernel(module=module, enable_backward=False)
    def list_candidates(active: wp.array(dtype=wp.int32), active_count: wp.array(dtype=wp.int32),
                        x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V),
                        neighbors: wp.array2d(dtype=wp.int32), bridged_slots: wp.array(dtype=wp.int32),
                        w: WellEvents, dt: T, p: P, stride: int):
        """Every bridged pair, once, whose straight flight in the drift reaches d_c
        (`listed_first`). A row whose farthest bridged pair (``far_sq``, from the force
        kernel) stays inside d_c at its particle's bound plus the fastest particle's is
        skipped whole."""
        k = wp.tid()
        dc = p.rupture_distance
        speed_bound = w.speed_bound
        far_sq = w.far_sq
        fastest = w.fastest[0]
        while k < active_count[0]:
            i = active[k]
            bridged = bridged_slots[i]
            if bridged > 0 and may_leave(far_sq[i], speed_bound[i] + fastest, dt, dc):
                xi = x[i]
                bound_i = speed_bound[i]
                for n in range(bridged):
                    slot = neighbors[i, n]
                    j = slot & INDEX_MASK
                    if i < j:  # once per pair (the full list holds it in both rows)
                        dr = slot_displacement(slot, x, xi, p.length)
                        if listed_first(wp.dot(dr, dr), bound_i + speed_bound[j], dr, v, f, i, j, dt, dc):
                            append(w, i, j, dr)
            k += stride

    @wp.func
    def root(label: wp.array(dtype=wp.int32), i: int):
        return label[label[i]]

    @wp.kernel(module=module, enable_backward=False)
    def join_labels(w: WellEvents, flags: wp.array(dtype=wp.int32), changed: int, stride: int):
        """Min-label propagation over the candidate pairs, with a jump through each label's own
        label; ``loops[changed]`` if a label fell. At its fixed point each component carries
        one label, a member whose label is itself."""
        e = wp.tid()
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        label = w.label
        while e < count:
            i = w.pairs.i[e]
            j = w.pairs.j[e]
            a = label[i]
            b = label[j]
            la = label[a]
            lb = label[b]
            m = wp.min(wp.min(a, b), wp.min(la, lb))
            if m < a or m < b or m < la or m < lb:
                wp.atomic_min(label, i, m)
                wp.atomic_min(label, j, m)
                wp.atomic_min(label, a, m)
                wp.atomic_min(label, b, m)
                w.loops[changed] = 1
            e += stride

    @wp.kernel(module=module, enable_backward=False)
    def reset_energy(w: WellEvents, flags: wp.array(dtype=wp.int32), stride: int):
        """Each component's energy to zero and each member's bound kept as the previous one;
        the closure loop goes on if the labels changed (``loops[GROWING]`` =
        ``loops[CHANGED]``; `list_more` may set it too)."""
        e = wp.tid()
        if e == 0:
            w.loops[GROWING] = w.loops[CHANGED]
            w.loops[CHANGED] = 0
            w.loops[RAISED] = 0
            w.tally[PASSES] = w.tally[PASSES] + wp.int64(1)
            w.epoch[0] = w.epoch[0] + wp.int64(1)
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        bound_now = w.bound_now
        bound_prev = w.bound_prev
        while e < count:
            i = w.pairs.i[e]
            j = w.pairs.j[e]
            w.energy[w.label[i]] = T(0.0)
            bound_prev[i] = bound_now[i]
            bound_prev[j] = bound_now[j]
            e += stride

    @wp.kernel(module=module, enable_backward=False)
    def gather_energy(w: WellEvents, flags: wp.array(dtype=wp.int32), stride: int):
        """Each component's sum of its members' squared speed bounds, each member counted once
        (by the entry that marks it first in this pass: the same sum to rounding)."""
        e = wp.tid()
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        speed_bound = w.speed_bound
        epoch = w.epoch[0]
        while e < count:
            for side in range(2):
                i = w.pairs.i[e]
                if side == 1:
                    i = w.pairs.j[e]
                if wp.atomic_max(w.counted, i, epoch) < epoch:
                    wp.atomic_add(w.energy, w.label[i], speed_bound[i] * speed_bound[i])
            e += stride

    @wp.kernel(module=module, enable_backward=False)
    def raise_bounds(w: WellEvents, flags: wp.array(dtype=wp.int32), stride: int):
        """Each member's speed bound: the root of its component's energy (never lowered);
        ``loops[RAISED]`` if one rose above its member's speed bound and its former closure
        bound for a member with another bridge (else no pair can join and `list_more` has
        nothing to do)."""
        e = wp.tid()
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        bound_now = w.bound_now
        speed_bound = w.speed_bound
        while e < count:
            bound = wp.sqrt(w.energy[w.label[w.pairs.i[e]]])
            for side in range(2):
                i = w.pairs.i[e]
                if side == 1:
                    i = w.pairs.j[e]
                if bound > bound_now[i]:
                    if bound > speed_bound[i] and bridges_of(w.bridged_slots, w.reverse_count, i) > 1:
                        w.loops[RAISED] = 1
                    bound_now[i] = bound
            e += stride

    @wp.func
    def closure_bounds(w: WellEvents, i: int):
        """Particle i's bound in the drift now and as of the previous closure pass: the larger
        of its speed bound and its closure bound (0 until raised: `drift_joined` clears it)."""
        return wp.max(w.speed_bound[i], w.bound_now[i]), wp.max(w.speed_bound[i], w.bound_prev[i])

    @wp.func
    def consider(i: int, j: int, x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), w: WellEvents,
                 dt: T, p: P):
        """Bridged pair (i, j) of a particle i whose bound rose in this pass: into the
        candidates if the raised bounds let it reach d_c and it is not listed yet: neither
        by `list_candidates` (`listed_first`) nor by an earlier pass (a bound of its raised
        before and those bounds let it reach d_c). Each pair joins once (the bounds only
        grow); left to j where j rose too and is the smaller (each pair looked at once)."""
        now_j, prev_j = closure_bounds(w, j)
        if now_j > prev_j and j < i:
            return
        now_i, prev_i = closure_bounds(w, i)
        a = wp.min(i, j)
        b = wp.max(i, j)
        dr = minimum_image(x[b] - x[a], p.length)
        r2 = wp.dot(dr, dr)
        dc = p.rupture_distance
        if may_leave(r2, now_i + now_j, dt, dc):
            raised_before = w.bound_prev[a] > T(0.0) or w.bound_prev[b] > T(0.0)
            if not (listed_first(r2, w.speed_bound[a] + w.speed_bound[b], dr, v, f, a, b, dt, dc)
                    or (raised_before and may_leave(r2, prev_i + prev_j, dt, dc))):
                append(w, a, b, dr)

    @wp.kernel(module=module, enable_backward=False)
    def list_more(x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V),
                  neighbors: wp.array2d(dtype=wp.int32), bridged_slots: wp.array(dtype=wp.int32), w: WellEvents,
                  flags: wp.array(dtype=wp.int32), dt: T, p: P, stride: int):
        """The bridged pairs that the raised bounds let reach d_c and the previous ones did
        not, found from the candidates' members whose bound rose (each walked once per pass,
        `consider`): a new candidate has such a member. A member's bridged partners are the
        bridged slots of its row and, with the half list, its ``reverse`` partners (the rows
        that hold it); a particle's bounds are its `closure_bounds`."""
        e = wp.tid()
        if w.loops[RAISED] == 0:
            return
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        epoch = w.epoch[0]
        capacity = w.reverse.shape[1]
        while e < count:
            for side in range(2):
                i = w.pairs.i[e]
                if side == 1:
                    i = w.pairs.j[e]
                now_i, prev_i = closure_bounds(w, i)
                walks = now_i > prev_i and bridges_of(w.bridged_slots, w.reverse_count, i) > 1
                if walks and wp.atomic_max(w.visited, i, epoch) < epoch:
                    for n in range(bridged_slots[i]):
                        consider(i, neighbors[i, n] & INDEX_MASK, x, v, f, w, dt, p)
                    if wp.static(HALF):
                        behind = w.reverse_count[i]
                        if behind > capacity:
                            wp.atomic_max(flags, BRIDGE_OVERFLOW, behind)
                            behind = capacity
                        for r in range(behind):
                            consider(i, w.reverse[i, r], x, v, f, w, dt, p)
            e += stride

    @wp.func
    def relative_velocity(v: wp.array(dtype=V), f: wp.array(dtype=V), impulse: wp.array(dtype=V), i: int, j: int,
                          dt: T):
        """v_j - v_i of the pair's present straight flight in the drift: the half-kicked
        velocities and the step's events so far."""
        return (kicked(v, f, j, dt) + impulse[j]) - (kicked(v, f, i, dt) + impulse[i])

    @wp.func
    def carried(vrel: V, fi: V, fj: V, s: T, dt: T):
        """The relative velocity at time s into the drift: the half-kicked velocities are the
        step's at its middle; the start-of-step forces f_i, f_j carry them back or on to s."""
        return vrel + (fj - fi) * (T(INV_M) * (s - T(0.5) * dt))

    @wp.func
    def crossing(start: V, vrel: V, t0: T, fi: V, fj: V, dt: T, dc: T):
        """A candidate's next event in the drift: its time, or NEVER. From t0 = max(clock_i,
        clock_j) the pair flies straight, x_j - x_i = `start` + vrel (t - t0); beyond d_c at
        t0 and moving apart: t0; inside: the outward root of |x_j - x_i| = d_c, if within
        the drift and the start-of-step forces do not turn it back before (its normal speed
        there, `carried`, positive)."""
        over = wp.dot(start, start) - dc * dc
        b = wp.dot(start, vrel)
        vv = wp.dot(vrel, vrel)
        s = T(NEVER)
        if over >= T(0.0):
            if b > T(0.0):
                s = t0
        elif vv > T(0.0):
            root = wp.sqrt(b * b - vv * over)  # the form without cancellation
            if b > T(0.0):
                s = t0 - over / (b + root)
            else:
                s = t0 + (root - b) / vv
        if s <= dt:
            point = start + vrel * (s - t0)
            if wp.dot(carried(vrel, fi, fj, s, dt), point) <= T(0.0):
                s = T(NEVER)
        else:
            s = T(NEVER)
        return s

    @wp.func
    def midpoint_key(q: V, length: T):
        """The quantised (x, y) of a point, as one int64 ordered by x, then y."""
        cells = T(TIE_CELLS)
        qx = wp.int64(wp.floor((q[0] / length + T(1.0)) * cells))
        qy = wp.int64(wp.floor((q[1] / length + T(1.0)) * cells))
        return (qx << wp.int64(TIE_BITS + 2)) + qy

    @wp.func
    def tie_key(xi: V, xj: V, start: V, length: T):
        """The pair's midpoint at the drift's start, seen from either particle (the smaller
        key: the same whichever is i)."""
        half = start * T(0.5)
        return wp.min(midpoint_key(xi + half, length), midpoint_key(xj - half, length))

    @wp.func
    def id_code(id_i: int, id_j: int):
        a = wp.int64(id_i)
        b = wp.int64(id_j)
        return (wp.min(a, b) << wp.int64(31)) + wp.max(a, b)

    @wp.kernel(module=module, enable_backward=False)
    def reset_best(w: WellEvents, flags: wp.array(dtype=wp.int32), stride: int):
        """A round's start: no event pending, each component's best keys unset."""
        e = wp.tid()
        if e == 0:
            w.loops[PENDING] = 0
            w.tally[ROUNDS] = w.tally[ROUNDS] + wp.int64(1)
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        label = w.label
        while e < count:
            r = root(label, w.pairs.i[e])
            w.best_time[r] = T(NEVER)
            w.best_tie[r] = wp.int64(1) << wp.int64(NO_KEY_BITS)
            w.best_code[r] = wp.int64(1) << wp.int64(NO_KEY_BITS)
            e += stride

    @wp.kernel(module=module, enable_backward=False)
    def crossing_times(v: wp.array(dtype=V), f: wp.array(dtype=V), w: WellEvents, flags: wp.array(dtype=wp.int32),
                       dt: T, p: P, stride: int):
        """Each bridged candidate's next crossing (`crossing`); each component's earliest."""
        e = wp.tid()
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        dc = p.rupture_distance
        impulse = w.impulse
        shift = w.shift
        clock = w.clock
        while e < count:
            s = T(NEVER)
            if w.bridged[e] == 1:
                i = w.pairs.i[e]
                j = w.pairs.j[e]
                vrel = relative_velocity(v, f, impulse, i, j, dt)
                t0 = wp.max(clock[i], clock[j])
                start = w.start[e] + (shift[j] - shift[i]) + vrel * t0
                s = crossing(start, vrel, t0, f[i], f[j], dt, dc)
                if s <= dt:
                    wp.atomic_min(w.best_time, root(w.label, i), s)
                    w.loops[PENDING] = 1
            w.time[e] = s
            e += stride

    @wp.kernel(module=module, enable_backward=False)
    def break_ties(x: wp.array(dtype=V), w: WellEvents, flags: wp.array(dtype=wp.int32), p: P, stride: int):
        """Among each component's earliest: the smallest midpoint key."""
        e = wp.tid()
        if e == 0 and w.loops[PENDING] == 0:
            w.tally[EMPTY_ROUNDS] = w.tally[EMPTY_ROUNDS] + wp.int64(1)
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        while e < count:
            s = w.time[e]
            if s <= T(NEVER * 0.5):
                i = w.pairs.i[e]
                r = root(w.label, i)
                if s == w.best_time[r]:
                    wp.atomic_min(w.best_tie, r, tie_key(x[i], x[w.pairs.j[e]], w.start[e], p.length))
            e += stride

    @wp.func
    def at_best_tie(x: wp.array(dtype=V), pair_i: wp.array(dtype=wp.int32), pair_j: wp.array(dtype=wp.int32),
                    start: wp.array(dtype=V), time: wp.array(dtype=T), label: wp.array(dtype=wp.int32),
                    best_time: wp.array(dtype=T), best_tie: wp.array(dtype=wp.int64), e: int, length: T):
        """Whether entry e has an event at its component's earliest time with its smallest
        midpoint key (`break_ties` done)."""
        s = time[e]
        if s > T(NEVER * 0.5):
            return False
        i = pair_i[e]
        r = root(label, i)
        return s == best_time[r] and tie_key(x[i], x[pair_j[e]], start[e], length) == best_tie[r]

    @wp.kernel(module=module, enable_backward=False)
    def break_codes(x: wp.array(dtype=V), w: WellEvents, flags: wp.array(dtype=wp.int32), p: P, stride: int):
        """Among those: the smallest id code (unique per pair)."""
        e = wp.tid()
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        while e < count:
            if at_best_tie(x, w.pairs.i, w.pairs.j, w.start, w.time, w.label, w.best_time, w.best_tie, e, p.length):
                i = w.pairs.i[e]
                j = w.pairs.j[e]
                wp.atomic_min(w.best_code, root(w.label, i), id_code(w.ids[i], w.ids[j]))
            e += stride

    @wp.func
    def unbond(neighbors: wp.array2d(dtype=wp.int32), latches: wp.array2d(dtype=wp.int32),
               bridged_slots: wp.array(dtype=wp.int32), row: int, partner: int):
        """Row `row`'s bridged slot of `partner` leaves the bridged block."""
        nb = bridged_slots[row]
        for n in range(nb):
            if (neighbors[row, n] & INDEX_MASK) == partner:
                latches[row, n] = 0
                bridged_slots[row] = move_slot(neighbors, latches, row, n, nb, False)
                return

    @wp.kernel(module=module, enable_backward=False)
    def apply_events(x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V), w: WellEvents,
                     neighbors: wp.array2d(dtype=wp.int32), bridged_slots: wp.array(dtype=wp.int32),
                     latches: wp.array2d(dtype=wp.int32), ruptures: wp.array(dtype=wp.int64),
                     flags: wp.array(dtype=wp.int32), dt: T, p: P, stride: int):
        """Each component's earliest event: at its time s, with n the line of centres and v_n
        > 0 the normal speed there, a rupture (v_n^2 > 2 dE / mu: v_n' = (v_n^2 - 2 dE /
        mu)^(1/2), counted by the row's particle, the slot out of the bridged block) or a
        reflection (v_n' = -v_n); half the change to each particle's ``impulse``, minus it
        times s to its ``shift``, s to both clocks, and the work owed where a core force acts
        to the entry (`wetmd.kernels.well_events`)."""
        e = wp.tid()
        count = listed(w.pairs.count, w.pairs.i.shape[0], flags, e)
        while e < count:
            i = w.pairs.i[e]
            j = w.pairs.j[e]
            if at_best_tie(x, w.pairs.i, w.pairs.j, w.start, w.time, w.label, w.best_time, w.best_tie, e, p.length):
                if id_code(w.ids[i], w.ids[j]) == w.best_code[root(w.label, i)]:
                    s = w.time[e]
                    vrel = relative_velocity(v, f, w.impulse, i, j, dt)
                    point = w.start[e] + (w.shift[j] - w.shift[i]) + vrel * s
                    normal = point / wp.length(point)
                    vn = wp.dot(carried(vrel, f[i], f[j], s, dt), normal)
                    after = -vn
                    broke = vn * vn > p.escape_speed_sq
                    if broke:
                        after = wp.sqrt(vn * vn - p.escape_speed_sq)
                    half = normal * ((after - vn) * T(0.5))
                    w.impulse[i] = w.impulse[i] - half
                    w.impulse[j] = w.impulse[j] + half
                    w.shift[i] = w.shift[i] + half * s
                    w.shift[j] = w.shift[j] - half * s
                    w.clock[i] = s
                    w.clock[j] = s
                    wp.atomic_add(w.tally, EVENTS, wp.int64(1))
                    # the event turns the velocities of time s; velocity Verlet's kicks weigh the
                    # forces with the kicked ones: against the trapezoid over the path flown (forces
                    # linear along it) the step gains half . [(F_j - F_i)_end - (F_j - F_i)_now] s / 2,
                    # owed back (nonzero only where a core force acts on i or j)
                    w.pairs.de[e] = w.pairs.de[e] + wp.dot(half, f[j] - f[i]) * s * T(0.5)
                    w.pairs.dv[e] = w.pairs.dv[e] + half * (T(-0.5) * s)
                    if broke:
                        w.bridged[e] = 0
                        ruptures[i] = ruptures[i] + wp.int64(1)
                        unbond(neighbors, latches, bridged_slots, i, j)
                        if wp.static(not HALF):
                            unbond(neighbors, latches, bridged_slots, j, i)
            e += stride

    return WellKernels(list_candidates, join_labels, reset_energy, gather_energy, raise_bounds, list_more,
                       reset_best, crossing_times, break_ties, break_codes, apply_events)
