"""Pair forces on the device: the core and bridge force laws, and the force kernel that
also carries the bridge state from step to step (formation, persistence, rupture), held
in the order of each particle's neighbour list: its bridged pairs first.

The bridge laws' own functions, in plain Python (the reference the tests hold these to)
and in Warp, are one module each in `wetmd.kernels.bridge_laws`; `wetmd.kernels.laws`
builds the bridge potential on them.
"""

from functools import lru_cache
from typing import NamedTuple

import warp as wp

from ..units import DIAMETER, MASS, REDUCED_MASS
from .bridge_laws import compiled_law, has_events
from .buffers import buffer_structs
from .features import Features
from .flags import EVENT_OVERFLOW
from .geometry import INDEX_MASK
from .params import kernel_types
from .well_events import well_struct


def slot_funcs(WET: bool):
    """`move_slot`, shared by the force kernel and the well's events (`wetmd.kernels.well_events`)."""

    @wp.func
    def move_slot(neighbors: wp.array2d(dtype=wp.int32), latches: wp.array2d(dtype=wp.int32), i: int, n: int,
                  nb: int, bond: bool):
        """Slot n of row i changes its bridge state (`bond`: formed): it swaps places, with
        its latch, with the first unbridged slot (a formation) or the last bridged one (a
        rupture), so the row keeps its bridged pairs first. Returns the new count of
        bridged slots."""
        boundary = wp.where(bond, nb, nb - 1)
        slot = neighbors[i, n]
        neighbors[i, n] = neighbors[i, boundary]
        neighbors[i, boundary] = slot
        if wp.static(WET):
            latch = latches[i, n]
            latches[i, n] = latches[i, boundary]
            latches[i, boundary] = latch
        return wp.where(bond, nb + 1, nb - 1)

    return move_slot


@lru_cache(maxsize=None)
def listed_func():
    """`listed` as a `@wp.func`: the entries of a list to visit, its count or, where it
    overflowed, its capacity (``flags[EVENT_OVERFLOW]`` raised once, by thread 0)."""

    @wp.func
    def listed(count: wp.array(dtype=wp.int32), capacity: int, flags: wp.array(dtype=wp.int32), k: int):
        n = count[0]
        if n > capacity:
            if k == 0:
                wp.atomic_max(flags, EVENT_OVERFLOW, n)
            n = capacity
        return n

    return listed


def has_jumps(features: Features) -> bool:
    """Whether the variant's bridge force jumps (a wet gas with a `JUMPS` law): its step
    lists the crossings' missed work and `apply_jumps` pays it."""
    return features.wet and compiled_law(features).JUMPS


def lists_contacts(features: Features) -> bool:
    """Whether the variant's step keeps a list of its bridged contacts (a wet gas whose law
    has no force jumps: shell, well): such a law's force kernel skips the bridged pairs in
    its flat part, so a pair whose cores part is not seen there; `settle_exits` pays the
    work the step missed where the cores' slope jumps, from the contacts of the step
    before, and the force kernel lists the contacts that begin."""
    return features.wet and not compiled_law(features).JUMPS


def _list_func(features: Features):
    """`list_work` as a `@wp.func`: a pair and the work its step missed into the step's
    pairs owed work (`wetmd.kernels.buffers`), which `apply_jumps` pays."""
    T, V, P = kernel_types(features)
    PAIRS = buffer_structs(features.precision).pairs

    @wp.func
    def list_work(i: int, j: int, work: T, owed: PAIRS):
        """Pair (i, j) into the step's pairs owed work, owed `work` (and nothing that depends
        on the end-of-step forces: ``dv`` 0)."""
        e = wp.atomic_add(owed.count, 0, 1)
        if e < owed.i.shape[0]:
            owed.i[e] = i
            owed.j[e] = j
            owed.de[e] = work
            owed.dv[e] = V()

    return list_work


class PairFuncs(NamedTuple):
    """The pair functions of one feature set (`@wp.func`s)."""

    core_force: object
    latched_scale: object
    bridge_force: object
    bridge_energy: object
    jump_work: object
    pay_work: object


class Payments(NamedTuple):
    """The kernels of a step's missed work (`payment_kernels`); all None in a dry gas."""

    apply_jumps: object
    settle_exits: object  # None for the laws with force jumps
    rename_events: object
    clear_count: object


def _pair_funcs(features: Features) -> PairFuncs:
    """The pair functions of one feature set as `@wp.func` (core force, latched stiffness,
    bridge force and energy, the missed work of a step, its payment), shared by the force
    kernel and the kernels that pay missed work."""
    T, V, P = kernel_types(features)
    HERTZ = features.core == "hertz"
    D = DIAMETER
    TWO_OVER_MU = 2.0 / REDUCED_MASS
    HALF_DT_OVER_M = 0.5 / MASS

    @wp.func
    def core_force(r: T, scale: T, p: P):
        """Repulsive core of stiffness `scale` * k: (|F| along the line of centres, U) for r < d."""
        delta = wp.max(T(D) - r, T(0.0))
        if wp.static(HERTZ):
            root = wp.sqrt(delta)
            return wp.vector(scale * p.stiffness * delta * root, scale * p.two_fifths_stiffness * delta * delta * root)
        return wp.vector(scale * p.stiffness * delta, scale * p.half_stiffness * delta * delta)

    @wp.func
    def latched_scale(latch: int, p: P):
        """The stiffness of a contact latched at level latch - 1 over the present one's:
        2^(level now - level latched) (`wetmd.md.model.MDModel.at_level`); 1 without a
        power where the contact began at the present level (nearly every one)."""
        if latch == p.level + 1:
            return T(1.0)
        return wp.pow(T(2.0), T(p.level + 1 - latch))

    law_profile, law_cumulative = compiled_law(features).warp_functions(T, P, D)

    @wp.func
    def cumulative(r: T, p: P):
        """Phi(r): the law's cumulative profile, r clamped to [r_f, r_r] (`wetmd.kernels.bridge_laws`)."""
        return law_cumulative(wp.clamp(r, p.formation_distance, p.rupture_distance), p)

    @wp.func
    def profile(r: T, p: P):
        """f(r): the law's force profile on [r_f, r_r); 0 elsewhere, the cores' overlap included."""
        if r < p.formation_distance or r >= p.rupture_distance:
            return T(0.0)
        return law_profile(r, p)

    @wp.func
    def bridge_force(r: T, p: P):
        """Bridged pair: the attraction dU_b/dr at distance r < d_c (none while the cores overlap)."""
        return p.capillary_scale * profile(r, p)

    @wp.func
    def bridge_energy(r: T, p: P):
        """Bridged pair: U_b at distance r < d_c (U_b(r_f) = 0 while the cores overlap)."""
        return p.capillary_scale * (cumulative(r, p) - p.phi_formation)

    @wp.func
    def jump_work(r_old: T, r: T, was: bool, bond: bool, scale: T, p: P):
        """The work the step's trapezoid misses on a pair's force from r_old to r [energy]:
        -(U(r) - U(r_old)) + (g(r_old) + g(r)) (r - r_old) / 2, with U and g = dU/dr the
        core's (stiffness `scale` k) and the bridge's in the pair's state at each end (no
        bridge unbridged; dE and no bridge force just ruptured). Velocity Verlet's change
        of the pair's kinetic energy is the trapezoid's to O(dt^2) (its shadow term), exact
        for a smooth force up to O(dt^3); where the force jumps, the trapezoid misses
        O(jump x step), and where its slope jumps (the core at contact), O(k step^2)."""
        core_old = core_force(r_old, scale, p)
        core_new = core_force(r, scale, p)
        u_old = core_old[1]
        g_old = -core_old[0]
        u_new = core_new[1]
        g_new = -core_new[0]
        if was:
            u_old = u_old + bridge_energy(r_old, p)
            g_old = g_old + bridge_force(r_old, p)
        if bond:
            u_new = u_new + bridge_energy(r, p)
            g_new = g_new + bridge_force(r, p)
        elif was:
            u_new = u_new + bridge_energy(p.rupture_distance, p)  # dE: climbed, then booked as dissipated
        return -(u_new - u_old) + T(0.5) * (g_old + g_new) * (r - r_old)

    @wp.func
    def pay_work(v: wp.array(dtype=V), f: wp.array(dtype=V), paid: wp.array(dtype=V), i: int, j: int, dr: V,
                 work: T, dt: T):
        """The missed work `work` of pair (i, j), dr = x_j - x_i, owed to its relative
        motion after the closing half kick (the velocities ``v`` plus the kick's ``f`` dt /
        2m to come): with n = dr / |dr| and u the normal relative speed, u' = sign(u) (u^2
        + 2 work / mu)^(1/2). Where the normal motion holds less than -work (a slow pair:
        u' = 0), the rest comes from the tangential relative motion, scaled; only a pair
        with less relative kinetic energy than -work in all keeps a remainder. The change
        is shared by the two (equal masses: momentum kept) and added to ``paid``, which
        the kick adds to ``v``. Every payment of a step is computed from the same
        velocities, whatever the order of the list, and two to one particle add up the
        same either way."""
        normal = dr / wp.length(dr)
        w = v[j] - v[i] + (f[j] - f[i]) * (T(HALF_DT_OVER_M) * dt)
        u = wp.dot(w, normal)
        target = u * u + T(TWO_OVER_MU) * work
        after = T(0.0)
        change = V()
        if target > T(0.0):
            after = wp.sqrt(target)
            if u < T(0.0):
                after = -after
        else:
            tangential = w - normal * u
            t2 = wp.dot(tangential, tangential)
            if t2 > T(0.0):
                change = tangential * (wp.sqrt(wp.max(t2 + target, T(0.0)) / t2) - T(1.0))
        half = (normal * (after - u) + change) * T(0.5)
        wp.atomic_sub(paid, i, half)
        wp.atomic_add(paid, j, half)

    return PairFuncs(core_force, latched_scale, bridge_force, bridge_energy, jump_work, pay_work)


def forces_kernel(features: Features, module: str, slot_displacement, with_energy: bool):
    """The force kernel of one feature set, in Warp module `module`; `with_energy` adds the
    potential energy (the kernel of the read-outs: the steps need only the forces)."""
    precision, WET = features.precision, features.wet
    compiled_law(features)  # an unknown name: a ValueError that lists the laws
    ENERGY = with_energy
    AT_DC = has_events(features)  # the law acts by events at d_c (`wetmd.kernels.well_events`)
    JUMPS = has_jumps(features) and not ENERGY  # the step's kernel lists the jumps' crossings
    CONTACTS = lists_contacts(features)  # both kernels list the contacts; the step's also their starts
    STARTS = CONTACTS and not ENERGY
    COUNTS = WET and ENERGY  # ``bridges_now``: the read-outs' (the well's steps count by slots and ``reverse_count``)
    T, V, P = kernel_types(features)
    MODULE = module
    HALF = features.layout == "half"
    D = DIAMETER
    pair = _pair_funcs(features)
    core_force, latched_scale, bridge_force, bridge_energy, jump_work = (
        pair.core_force, pair.latched_scale, pair.bridge_force, pair.bridge_energy, pair.jump_work)

    move_slot = slot_funcs(WET)
    list_work = _list_func(features)
    WELL = well_struct(precision)

    @wp.func
    def behind(reverse: wp.array2d(dtype=wp.int32), reverse_count: wp.array(dtype=wp.int32), j: int, i: int):
        """The half list's bridged pair (i, j), i < j, in row i: i into j's ``reverse``
        partners (the well's closure walks them); the count goes on past the capacity, which
        the closure flags."""
        r = reverse_count[j]
        if r < reverse.shape[1]:
            reverse[j, r] = i
        reverse_count[j] = r + 1

    PARTICLES, ROWS, BRIDGES, PAIRS, CONTACTS_LIST = buffer_structs(precision)

    @wp.func
    def old_displacement(i: int, j: int, dr: V, v: wp.array(dtype=V), shift: wp.array(dtype=V), dt: T):
        """x_j - x_i before the drift just made, from dr after it: the drift moved x by v dt
        and, with the well law, by the step's ``shift`` (`wetmd.kernels.well_events`: the flight with the
        velocity before an event up to it)."""
        before = dr - (v[j] - v[i]) * dt
        if wp.static(AT_DC):
            before = before - (shift[j] - shift[i])
        return before

    @wp.func
    def list_jump(i: int, j: int, dr: V, r: T, was: bool, bond: bool, scale: T, v: wp.array(dtype=V),
                  shift: wp.array(dtype=V), dt: T, p: P, owed: PAIRS):
        """List pair (i, j), displacement dr at distance r after the drift, if its bridge
        formed or ruptured in this step, or (bridged) it crossed the formation distance or
        the cores' contact, with the work its step missed (`jump_work`) from its distance
        before the drift (`old_displacement`)."""
        r_old = wp.length(old_displacement(i, j, dr, v, shift, dt))
        rf = p.formation_distance
        if was != bond or (r_old - rf) * (r - rf) < T(0.0) or (r_old - T(D)) * (r - T(D)) < T(0.0):
            list_work(i, j, jump_work(r_old, r, was, bond, scale, p), owed)

    @wp.func
    def list_contact(i: int, j: int, dr: V, r: T, was: bool, scale: T, v: wp.array(dtype=V),
                     shift: wp.array(dtype=V), dt: T, p: P, contacts: CONTACTS_LIST, owed: PAIRS):
        """A bridged pair (i, j) whose cores touch at distance r < d after the drift (laws
        without force jumps): into the list of contacts, with r and its stiffness `scale`
        (`settle_exits` looks at it after the next drift); in the steps' kernel, if the
        contact began in this step (its distance before the drift, `old_displacement`, at
        least d), with the work the step missed at the cores' contact."""
        c = wp.atomic_add(contacts.count, 0, 1)
        if c < contacts.i.shape[0]:
            contacts.i[c] = i
            contacts.j[c] = j
            contacts.r[c] = r
            contacts.scale[c] = scale
        if wp.static(STARTS):
            r_old = wp.length(old_displacement(i, j, dr, v, shift, dt))
            if r_old >= T(D):
                list_work(i, j, jump_work(r_old, r, was, True, scale, p), owed)

    def forces(rows: ROWS, bridges: BRIDGES, particles: PARTICLES, potential: wp.array(dtype=T), owed: PAIRS,
               contacts: CONTACTS_LIST, well: WELL, p: P, dt: T, stride: int):
        """Forces, bridge formation and rupture (and with `with_energy` the potential
        energy, half per pair, and ``bridges_now``, each particle's bridges: the read-outs'
        quantities) of the particles with neighbours, i = active[k] for
        k < active_count[0]: thread t takes k = t, t + stride, ... (stride = the launch
        dimension), so the count need not be read on the host.

        Row i's first ``bridged_slots[i]`` slots hold its bridged pairs, the rest the
        others: no state to load per pair, and the test "bridged?" is n < that count,
        which a branch predictor follows. A bridge that forms moves its slot to the end
        of the bridged block, one that ruptures to the start of the unbridged block (a
        swap within the row; each thread writes only its own rows). A bridge persists
        while r < d_c, ruptures at r >= d_c (counted by the smaller index; dE leaves U_b),
        and forms when an unbridged pair comes closer than the formation distance. At
        fixed positions the kernel is idempotent (the bridge decisions are already taken),
        so the energy kernel may run after the step's. A pair beyond its reach (d or the
        formation distance; d_c if bridged), or bridged in the force-free, energy-free
        part of the shell law (between d and d_c - w), tested on r^2 with margins, costs
        no square root or division and adds nothing (the sums are those of adding zeros,
        bit for bit).

        Half list (``layout == "half"``, the CPU, whose one thread runs the whole loop):
        each pair sits in the row of its smaller slot only and is computed once, the
        force, energy and overlap applied to both particles; the particles with
        neighbours are cleared first, and a bridge counts for both.

        A particle's bridges are not limited here (the slots hold them); `max_bridges`
        bounds the table they are collected into, which flags an overflow.

        Stiffness latched per contact (``latches``, beside the slots): a bridged pair
        whose cores touch keeps the stiffness level at which the contact began (latch =
        level + 1; 0 while the cores are apart), so a change of `p.level` (the adaptive
        core) never acts on a contact in progress: every collision stays elastic. Every
        core contact of a wet gas is bridged (the thin film forms at contact, the thick
        film before it); the dry gas has one level. A latch is cleared at the list builds,
        which keep latches only for pairs in contact; a pair that touches again before the
        next build, after a change of level, keeps its former stiffness, elastic all the
        same.

        The well law (no bridge force): its events at d_c are found and applied before
        the drift (`wetmd.kernels.well_events`, which also ruptures its bridges); here a
        bridged pair stays bridged at any distance, and ``far_sq[i]`` takes the largest
        squared distance of row i's bridged pairs [d^2] (the next step's listing skips a
        row whose pairs all stay inside d_c; unread for the other laws); with the half
        list each bridged pair (i, j) of row i also goes into j's ``reverse`` partners, so
        that a particle's bridges are its row's bridged slots and its ``reverse_count``
        (the speed bounds and the closure count them so).

        The laws whose force jumps (`JUMPS`: where a bridge forms or ruptures, and at the
        thick film's formation distance; at contact the core's slope jumps and a thin-film
        bridge's pull starts or stops): the steps' kernel lists each pair (once) that
        crossed one of them in the step, with the work the step missed there
        (`list_jump`), which `apply_jumps` pays to the pair's normal motion with the
        closing half kick: the step then accounts for the crossing to
        second order (the read-outs' kernel lists nothing: it takes no decision the step
        did not). The laws without force jumps (`lists_contacts`): both kernels list the
        bridged contacts at the step's end (`list_contact`; `settle_exits` finds those
        that end in the next drift), the steps' kernel also the missed work of those that
        began in this one. ``v`` holds the half-kicked velocities of the drift just made;
        ``dt`` is its length.
        """
        active, neighbors, neighbor_count, latches = rows.active, rows.neighbors, rows.neighbor_count, rows.latches
        bridged_slots, bridges_now = bridges.bridged_slots, bridges.bridges_now
        x, v, f, shift = particles.x, particles.v, particles.f, particles.shift
        ruptures, overlap = particles.ruptures, particles.overlap
        far_sq, reverse, reverse_count = well.far_sq, well.reverse, well.reverse_count
        k = wp.tid()
        count = rows.active_count[0]
        if wp.static(HALF):
            c = k
            while c < count:
                i = active[c]
                f[i] = V()
                if wp.static(ENERGY):
                    potential[i] = T(0.0)
                if wp.static(COUNTS):
                    bridges_now[i] = 0
                if wp.static(AT_DC):
                    reverse_count[i] = 0
                c += stride
        while k < count:  # a grid-stride loop: one thread per particle on CUDA, one for all on the CPU
            i = active[k]
            xi = x[i]
            fi = V()
            ui = T(0.0)
            worst = overlap[i]
            now = int(0)
            row_count = neighbor_count[i]
            far = T(0.0)  # the well: the row's largest squared bridged distance
            nb = int(0)
            if wp.static(WET):
                nb = bridged_slots[i]
            n = int(0)
            while n < row_count:
                slot = neighbors[i, n]
                j = slot & INDEX_MASK
                dr = slot_displacement(slot, x, xi, p.length)
                r2 = wp.dot(dr, dr)
                was = bool(False)
                if wp.static(WET):
                    was = n < nb
                step = int(1)
                reach_sq = p.free_reach_sq
                flat = bool(False)
                if was:
                    reach_sq = p.bridged_reach_sq
                    flat = r2 > p.flat_low_sq and r2 < p.flat_high_sq
                if flat:  # in the law's flat part: no force, no energy, stays bridged, cores apart
                    if wp.static(AT_DC):
                        far = wp.max(far, r2)
                        if wp.static(HALF):
                            behind(reverse, reverse_count, j, i)
                    if wp.static(COUNTS):
                        now += 1
                        if wp.static(HALF):
                            bridges_now[j] = bridges_now[j] + 1
                elif r2 < reach_sq:
                    r = wp.sqrt(r2)
                    scale = T(1.0)
                    if wp.static(WET):
                        if r < T(D) and (was or r < p.formation_distance):  # a bridged contact
                            latch = latches[i, n]
                            if latch == 0:  # it begins: latch the present level
                                latch = p.level + 1
                                latches[i, n] = latch
                            scale = latched_scale(latch, p)
                    pair = core_force(r, scale, p)
                    magnitude = -pair[0]
                    energy = T(0.0)
                    if wp.static(ENERGY):
                        energy = pair[1]
                    worst = wp.max(worst, T(D) - r)
                    if wp.static(WET):
                        bond = bool(False)
                        if was:
                            if r < p.rupture_distance:
                                bond = True
                            elif wp.static(AT_DC):
                                bond = True  # the well's events are decided before the drift (`wetmd.kernels.well_events`)
                            elif i < j:
                                ruptures[i] = ruptures[i] + wp.int64(1)
                        elif r < p.formation_distance:
                            bond = True
                        if bond:
                            if wp.static(AT_DC):
                                far = wp.max(far, r2)
                                if wp.static(HALF):
                                    behind(reverse, reverse_count, j, i)
                            magnitude = magnitude + bridge_force(r, p)
                            if wp.static(ENERGY):
                                energy = energy + bridge_energy(r, p)
                            if wp.static(COUNTS):
                                now += 1
                                if wp.static(HALF):
                                    bridges_now[j] = bridges_now[j] + 1
                        if wp.static(JUMPS):
                            if (was or bond) and (wp.static(HALF) or i < j):
                                list_jump(i, j, dr, r, was, bond, scale, v, shift, dt, p, owed)
                        if wp.static(CONTACTS):
                            if bond and r < T(D) and (wp.static(HALF) or i < j):
                                list_contact(i, j, dr, r, was, scale, v, shift, dt, p, contacts, owed)
                        if bond != was:
                            nb = move_slot(neighbors, latches, i, n, nb, bond)
                            step = int(bond)  # a rupture brings an unvisited bridged pair into slot n
                    force = (dr / r) * magnitude
                    fi = fi + force
                    if wp.static(ENERGY):
                        ui = ui + T(0.5) * energy
                    if wp.static(HALF):
                        f[j] = f[j] - force
                        if wp.static(ENERGY):
                            potential[j] = potential[j] + T(0.5) * energy
                        overlap[j] = wp.max(overlap[j], T(D) - r)
                elif was:  # surely beyond d_c: the bridge ruptures
                    latches[i, n] = 0
                    nb = move_slot(neighbors, latches, i, n, nb, False)
                    step = 0
                    if i < j:
                        ruptures[i] = ruptures[i] + wp.int64(1)
                    if wp.static(JUMPS):
                        if wp.static(HALF) or i < j:
                            list_jump(i, j, dr, wp.sqrt(r2), True, False, T(1.0), v, shift, dt, p, owed)
                n += step
            if wp.static(WET):
                bridged_slots[i] = nb
            if wp.static(AT_DC):
                far_sq[i] = far
            if wp.static(HALF):
                f[i] = f[i] + fi
                if wp.static(ENERGY):
                    potential[i] = potential[i] + ui
                if wp.static(COUNTS):
                    bridges_now[i] = bridges_now[i] + now
            else:
                f[i] = fi
                if wp.static(ENERGY):
                    potential[i] = ui
                if wp.static(COUNTS):
                    bridges_now[i] = now
            overlap[i] = worst
            k += stride

    forces.__name__ = "forces_and_energy" if ENERGY else "forces"  # two kernels of one module
    forces.__qualname__ = f"forces_kernel.<locals>.{forces.__name__}"
    return wp.kernel(forces, module=MODULE, enable_backward=False)


def idle_kernel(features: Features, module: str):
    """`clear_idle`: zero force and energy of the particles with no neighbour within the
    list radius (``reach_count`` 0, written by the list build), which the force kernel,
    visiting only the active particles, leaves as they were; run after every list build."""
    T, V, P = kernel_types(features)

    @wp.kernel(module=module, enable_backward=False)
    def clear_idle(reach_count: wp.array(dtype=wp.int32), f: wp.array(dtype=V), potential: wp.array(dtype=T)):
        i = wp.tid()
        if reach_count[i] == 0:
            f[i] = V()
            potential[i] = T(0.0)

    return clear_idle


def payment_kernels(features: Features, module: str, minimum_image) -> Payments:
    """(`apply_jumps`, `settle_exits`, `rename_events`, `clear_count`): the kernels of a
    step's missed work, each a grid-stride loop over its list (one thread on the CPU, which
    also clears the list's count; on CUDA `clear_count` does after it).

    The step's pairs owed work (``owed``, `wetmd.kernels.buffers`): where the force jumps
    (`list_jump`), where a contact begins (`list_contact`) or ends (`settle_exits`), and,
    with the well law, where an event at d_c fell in a step in which a core force acts on
    one of the pair (`wetmd.kernels.well_events`). Each owes ``de`` plus ``dv`` . (f_j -
    f_i) with the end-of-step forces f, and is paid by `apply_jumps` after the force
    kernel, before the closing half kick, along the pair's line of centres then
    (`pay_work`: momentum kept). A list rebuild may renumber the particles in between
    (the reorder): `rename_events` renames the listed pairs with it.

    `settle_exits` (after the drift, before the rebuild): the contacts the force kernel
    listed at the end of the step before (`list_contact`, with their distance and
    stiffness then); a pair now apart (r >= d) ended its contact in this drift and is owed
    the work the step missed from its distance then to its distance now, both from the
    positions (exact: walls and the well's events included). More events or contacts
    than the lists hold raise ``flags[EVENT_OVERFLOW]``."""
    T, V, P = kernel_types(features)
    D = DIAMETER
    pair = _pair_funcs(features)
    jump_work, pay_work = pair.jump_work, pair.pay_work
    list_work = _list_func(features)
    listed = listed_func()
    structs = buffer_structs(features.precision)
    PAIRS, CONTACTS_LIST = structs.pairs, structs.contacts

    @wp.kernel(module=module, enable_backward=False)
    def apply_jumps(owed: PAIRS, x: wp.array(dtype=V), v: wp.array(dtype=V), f: wp.array(dtype=V),
                    paid: wp.array(dtype=V), dt: T, flags: wp.array(dtype=wp.int32), p: P, stride: int):
        e = wp.tid()
        count = listed(owed.count, owed.i.shape[0], flags, e)
        while e < count:
            i = owed.i[e]
            j = owed.j[e]
            work = owed.de[e] + wp.dot(owed.dv[e], f[j] - f[i])
            if work != T(0.0):
                pay_work(v, f, paid, i, j, minimum_image(x[j] - x[i], p.length), work, dt)
            e += stride
        if stride == 1:
            owed.count[0] = 0

    @wp.kernel(module=module, enable_backward=False)
    def rename_events(inverse: wp.array(dtype=wp.int32), owed: PAIRS, stride: int):
        """The listed pairs' particles renamed by a reorder (``inverse``: old slot -> new)."""
        e = wp.tid()
        count = wp.min(owed.count[0], owed.i.shape[0])
        while e < count:
            owed.i[e] = inverse[owed.i[e]]
            owed.j[e] = inverse[owed.j[e]]
            e += stride

    settle_exits = None
    if lists_contacts(features):

        @wp.kernel(module=module, enable_backward=False)
        def settle_exits(contacts: CONTACTS_LIST, x: wp.array(dtype=V), owed: PAIRS, flags: wp.array(dtype=wp.int32),
                         p: P, stride: int):
            c = wp.tid()
            count = listed(contacts.count, contacts.i.shape[0], flags, c)
            while c < count:
                i = contacts.i[c]
                j = contacts.j[c]
                r = wp.length(minimum_image(x[j] - x[i], p.length))
                if r >= T(D):
                    work = jump_work(contacts.r[c], r, True, r < p.rupture_distance, contacts.scale[c], p)
                    list_work(i, j, work, owed)
                c += stride
            if stride == 1:
                contacts.count[0] = 0

    @wp.kernel(module=module, enable_backward=False)
    def clear_count(count: wp.array(dtype=wp.int32)):
        count[0] = 0

    return Payments(apply_jumps, settle_exits, rename_events, clear_count)
