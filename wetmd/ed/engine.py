"""The event-driven engine: hard spheres with the hysteretic square well, exact.

Roles follow DynamO's: free flight (`flight`), interaction outcomes (`collisions`),
boundaries (elastic walls in z, periodic faces), a cell list, and a scheduler.

Scheduler: one entry per particle in a `heapq`, its earliest predicted event
(pair event, wall, or cell crossing). Every velocity change of a particle bumps
its event counter; an entry whose counters no longer match is stale and, when it
surfaces, its particle is predicted anew (lazy invalidation). Particles keep their
own time stamp and are streamed to the present only when touched ("delayed
states"). Sampling is the caller's `advance_to(t)`: events up to t are processed,
then every particle is streamed to t.

Bookkeeping is exact: ``E_kin + dE * ruptures + core losses = E_kin(0)`` to
rounding, checked by `energy_error` and `validate`.
"""

from __future__ import annotations

import heapq
import math
import time as wallclock
from dataclasses import dataclass

import numpy as np

from ..box import Box
from ..guards import EVENT_DRIVEN_ENERGY_TOLERANCE
from ..records import from_flat, to_flat
from ..scene import Scene
from ..state import State, normalise_pairs
from ..units import DIAMETER, MASS, REDUCED_MASS
from .collisions import core_collision, well_edge
from .flight import INF, time_to_reach_inward, time_to_reach_outward
from .model import EDModel

CORE, EDGE, FORM, WALL, CELL = range(5)
"""Event kinds: core contact at d; bridged pair at d_c going out; unbridged pair at
d_c coming in (thick film: the bridge forms); wall; cell crossing."""

OVERLAP_TOLERANCE = 1e-9
"""Relative tolerance [d] on r >= d and r <= d_c in `validate` (rounding only)."""


@dataclass
class EDClock:
    """The event-driven engine's clock and ledger, saved and restored whole (its fields are
    the checkpoint's scalars): the time [tau], events and ruptures so far, the energy the
    cores dissipated (restitution < 1) [dE], E_kin + E_diss at the start [dE], wall time [s]."""

    time: float
    events: int
    ruptures: int
    core_losses: float
    initial_energy: float
    wall_time: float

    @classmethod
    def from_saved(cls, saved: dict) -> "EDClock":
        return from_flat(cls, saved)


class EventDrivenEngine:
    """Exact event-driven simulation of the scene's wet granular gas.

    Args:
        scene: validated parameters (film model, d_c, dE, restitution, boundaries).
        state: initial state; its bridges are taken as given.
        form_inside: thick film only: bridge every pair already inside d_c (a new
            run); off when restoring, where the saved bridges are exact.
    """

    name = "ed"

    def __init__(self, scene: Scene, state: State, form_inside: bool = True, clock: EDClock | None = None):
        self.model = model = EDModel.of(scene)
        self.box = Box(model.length, model.periodic_z)
        if not np.isclose(state.box_length, self.box.length, rtol=1e-12):
            raise ValueError(f"state box {state.box_length} differs from the scene's {self.box.length}")
        self.n = state.n_particles
        self._length = self.box.length
        self._half = 0.5 * self._length
        self._dc = model.rupture_distance
        self._dc2 = self._dc**2
        self._d2 = DIAMETER**2
        self._rupture_energy = model.rupture_energy
        self._restitution = model.restitution
        self._thick = model.film == "thick"
        self._walls = not model.periodic_z

        if clock is None:  # a new run from `state`
            clock = EDClock(time=state.time, events=state.step, ruptures=state.ruptures,
                            core_losses=state.dissipated - state.ruptures * self._rupture_energy,
                            initial_energy=state.kinetic_energy() + state.dissipated, wall_time=0.0)
        self._v = state.velocities.tolist()
        self.events = clock.events
        self._ruptures = clock.ruptures
        self._core_losses = clock.core_losses
        self._partners: list[set[int]] = [set() for _ in range(self.n)]
        for i, j in normalise_pairs(state.bridges).tolist():
            self._bond(i, j)
        if self._thick and form_inside:
            for i, j in self.box.pairs_within(state.positions, self._dc).tolist():
                self._bond(i, j)
        self._initial_energy = clock.initial_energy
        self.wall_time = clock.wall_time

        self._n_cells = model.cells
        self._cell_width = self._length / self._n_cells
        self._stencils: dict[tuple[int, int, int], tuple] = {}
        self._start_from(state.positions, state.images, clock.time)

    def _start_from(self, positions: np.ndarray, images: np.ndarray, time: float) -> None:
        """(Re)start the schedule: all particles at `time`, cells from the positions, a fresh heap."""
        positions, images = self.box.wrap(positions, images)
        self._x = positions.tolist()
        self._images = images.tolist()
        self._t_last = [time] * self.n
        self.time = time
        self._counter = [0] * self.n
        self._cells: dict[tuple[int, int, int], set[int]] = {}
        self._cell_of: list[list[int]] = []
        for i, p in enumerate(self._x):
            c = [min(int(p[k] // self._cell_width), self._n_cells - 1) for k in range(3)]
            self._cell_of.append(c)
            self._cells.setdefault(tuple(c), set()).add(i)
        self._heap: list = []
        for i in range(self.n):
            self._predict(i)

    def synchronize(self) -> None:
        """Stream every particle to the present and rebuild cells and schedule from scratch.

        The driver does this at every sample, so a run restored from any sample's
        checkpoint continues bit for bit like the uninterrupted one.
        """
        state = self.state()
        self._start_from(state.positions, state.images, self.time)

    def clock(self) -> EDClock:
        """The engine's clock and ledger now."""
        return EDClock(time=self.time, events=self.events, ruptures=self._ruptures, core_losses=self._core_losses,
                       initial_energy=self._initial_energy, wall_time=self.wall_time)

    def checkpoint(self) -> dict:
        """Everything `restore` needs (call right after `synchronize`): the particles and
        bridges, and the `clock` whole."""
        state = self.state()
        return {"positions": state.positions, "velocities": state.velocities, "images": state.images,
                "bridges": state.bridges, **to_flat(self.clock())}

    @classmethod
    def restore(cls, scene: Scene, saved: dict) -> "EventDrivenEngine":
        """The engine as it was when `checkpoint` was taken, built whole from it (the
        bridges as saved: no thick-film formation at the start)."""
        state = State(saved["positions"], saved["velocities"], scene.box_length, saved["images"], saved["bridges"])
        return cls(scene, state, form_inside=False, clock=EDClock.from_saved(saved))

    # ------------------------------------------------------------------ bonds
    def _bond(self, i: int, j: int) -> None:
        self._partners[i].add(j)
        self._partners[j].add(i)

    def _unbond(self, i: int, j: int) -> None:
        self._partners[i].discard(j)
        self._partners[j].discard(i)

    # ------------------------------------------------------------------ motion
    def _stream(self, i: int) -> None:
        """Move particle i along its free flight to the present time."""
        dt = self.time - self._t_last[i]
        if dt != 0.0:
            p, v = self._x[i], self._v[i]
            p[0] += v[0] * dt
            p[1] += v[1] * dt
            p[2] += v[2] * dt
            self._t_last[i] = self.time

    def _relative(self, i: int, j: int, now: float):
        """Minimum-image dr = r_j - r_i and dv = v_j - v_i at time `now` (`Box.nearest_image`)."""
        pi, pj, vi, vj = self._x[i], self._x[j], self._v[i], self._v[j]
        ti, tj = now - self._t_last[i], now - self._t_last[j]
        dx, dy, dz = self.box.nearest_image(
            pj[0] + vj[0] * tj - pi[0] - vi[0] * ti,
            pj[1] + vj[1] * tj - pi[1] - vi[1] * ti,
            pj[2] + vj[2] * tj - pi[2] - vi[2] * ti,
        )
        return dx, dy, dz, vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]

    # ------------------------------------------------------------------ prediction
    def _stencil(self, cell: tuple[int, int, int]) -> tuple:
        """The distinct cells within one cell of `cell` (periodic wrap; walls cut in z), cached."""
        keys = self._stencils.get(cell)
        if keys is None:
            cx, cy, cz = cell
            n = self._n_cells
            found = []
            for ox in (-1, 0, 1):
                for oy in (-1, 0, 1):
                    for oz in (-1, 0, 1):
                        z = cz + oz
                        if self._walls and not 0 <= z < n:
                            continue
                        key = ((cx + ox) % n, (cy + oy) % n, z % n)
                        if key not in found:
                            found.append(key)
            keys = self._stencils[cell] = tuple(found)
        return keys

    def _boundary_event(self, i: int) -> tuple[float, int, int]:
        """(time from the particle's own time stamp, kind, code) of its next wall or cell crossing."""
        p, v, c = self._x[i], self._v[i], self._cell_of[i]
        w = self._cell_width
        best, kind, code = INF, CELL, 0
        for k in range(3):
            vk = v[k]
            if vk > 0.0:
                t = ((c[k] + 1) * w - p[k]) / vk
                axis_code = 2 * k + 1
            elif vk < 0.0:
                t = (c[k] * w - p[k]) / vk
                axis_code = 2 * k
            else:
                continue
            if k == 2 and self._walls:
                if (vk > 0.0 and c[k] == self._n_cells - 1) or (vk < 0.0 and c[k] == 0):
                    continue  # the wall comes first
            if t < best:
                best, code = t, axis_code
        if self._walls and v[2] != 0.0:
            wall = (self.box.wall_high - p[2]) / v[2] if v[2] > 0.0 else (self.box.wall_low - p[2]) / v[2]
            if wall < best:
                best, kind, code = wall, WALL, 0
        return max(best, 0.0), kind, code

    def _predict(self, i: int) -> None:
        """Push particle i's earliest event (stamped with the current counters).

        The hot loop of the engine: the pair event with every particle of the 27 cells
        around i's, written out inline.
        An unbridged pair that recedes has no event ahead (neither contact nor, thick
        film, formation), so it is skipped after the dot product.
        """
        now = self.time
        t_own, kind, code = self._boundary_event(i)
        best = self._t_last[i] + t_own
        partner = -1 - code
        x, v, t_last = self._x, self._v, self._t_last
        half, length, walls = self._half, self._length, self._walls
        d2, dc2, thick = self._d2, self._dc2, self._thick
        bonded = self._partners[i]
        xi, vi = x[i], v[i]
        ti = now - t_last[i]
        px, py, pz = xi[0] + vi[0] * ti, xi[1] + vi[1] * ti, xi[2] + vi[2] * ti
        vx, vy, vz = vi
        cells = self._cells
        for key in self._stencil(tuple(self._cell_of[i])):
            members = cells.get(key)
            if not members:
                continue
            for j in members:
                if j == i:
                    continue
                pj, vj = x[j], v[j]
                tj = now - t_last[j]
                dvx, dvy, dvz = vj[0] - vx, vj[1] - vy, vj[2] - vz
                dx = pj[0] + vj[0] * tj - px
                dy = pj[1] + vj[1] * tj - py
                dz = pj[2] + vj[2] * tj - pz
                # `Box.nearest_image`, inlined (positions lie in [0, L), so one fold suffices; a
                # call per pair is the loop's largest cost); tests hold the two folds together
                if dx > half:
                    dx -= length
                elif dx < -half:
                    dx += length
                if dy > half:
                    dy -= length
                elif dy < -half:
                    dy += length
                if not walls:
                    if dz > half:
                        dz -= length
                    elif dz < -half:
                        dz += length
                b = dx * dvx + dy * dvy + dz * dvz
                if b >= 0.0 and j not in bonded:
                    continue
                a = dvx * dvx + dvy * dvy + dvz * dvz
                r2 = dx * dx + dy * dy + dz * dz
                dt, pair_kind = time_to_reach_inward(b, a, r2 - d2), CORE
                if j in bonded:
                    edge = time_to_reach_outward(b, a, r2 - dc2)
                    if edge <= dt:
                        dt, pair_kind = edge, EDGE
                elif thick:
                    form = time_to_reach_inward(b, a, r2 - dc2)
                    if form <= dt:
                        dt, pair_kind = form, FORM
                if now + dt < best:
                    best, kind, partner = now + dt, pair_kind, j
        count_j = self._counter[partner] if partner >= 0 else 0
        heapq.heappush(self._heap, (best, i, partner, kind, self._counter[i], count_j))

    # ------------------------------------------------------------------ events
    def _pair(self, i: int, j: int, kind: int) -> None:
        self._stream(i)
        self._stream(j)
        dx, dy, dz, dvx, dvy, dvz = self._relative(i, j, self.time)
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        nx, ny, nz = dx / r, dy / r, dz / r
        vn = dvx * nx + dvy * ny + dvz * nz
        # every pair event changes the pair's future (velocities or bridge), so both
        # particles' other predictions involving them are invalidated
        self._counter[i] += 1
        self._counter[j] += 1
        if kind == FORM:
            self._bond(i, j)
            return
        if kind == CORE:
            dvn = core_collision(vn, self._restitution)
            self._core_losses += 0.5 * REDUCED_MASS * vn * vn * (1.0 - self._restitution**2)
            if j not in self._partners[i]:
                self._bond(i, j)  # thin film: the bridge forms at contact
        else:
            dvn, ruptured = well_edge(vn, self._rupture_energy)
            if ruptured:
                self._unbond(i, j)
                self._ruptures += 1
        half = 0.5 * dvn
        vi, vj = self._v[i], self._v[j]
        vi[0] -= half * nx
        vi[1] -= half * ny
        vi[2] -= half * nz
        vj[0] += half * nx
        vj[1] += half * ny
        vj[2] += half * nz

    def _cross_cell(self, i: int, code: int) -> None:
        self._stream(i)
        axis, up = divmod(code, 2)
        c = self._cell_of[i]
        members = self._cells[tuple(c)]
        members.discard(i)
        if not members:
            del self._cells[tuple(c)]
        c[axis] += 1 if up else -1
        periodic_axis = axis < 2 or not self._walls
        if periodic_axis and c[axis] == self._n_cells:
            c[axis] = 0
            self._x[i][axis] -= self._length
            self._images[i][axis] += 1
        elif periodic_axis and c[axis] < 0:
            c[axis] = self._n_cells - 1
            self._x[i][axis] += self._length
            self._images[i][axis] -= 1
        self._cells.setdefault(tuple(c), set()).add(i)

    def _process_until(self, limit: float) -> None:
        """Process, in time order, every valid event at or before time `limit`."""
        heap = self._heap
        while heap and heap[0][0] <= limit:
            t, i, j, kind, count_i, count_j = heapq.heappop(heap)
            if count_i != self._counter[i]:
                continue  # i changed velocity since: a newer entry of i exists
            self.time = t
            if j >= 0 and count_j != self._counter[j]:
                self._predict(i)  # the partner changed: predict i anew
                continue
            self.events += 1
            if kind == CELL:
                self._cross_cell(i, -1 - j)
                self._predict(i)
            elif kind == WALL:
                self._stream(i)
                self._v[i][2] = -self._v[i][2]
                self._counter[i] += 1
                self._predict(i)
            else:
                self._pair(i, j, kind)
                self._predict(i)
                self._predict(j)

    # ------------------------------------------------------------------ public
    def advance_to(self, t: float) -> None:
        """Process every event up to time `t` [time] and stream all particles to `t`."""
        if t < self.time:
            raise ValueError(f"advance_to({t}): the engine is already at time {self.time}")
        start = wallclock.perf_counter()
        self._process_until(t)
        self.time = t
        self.wall_time += wallclock.perf_counter() - start

    def state(self) -> State:
        """The current state (all particles streamed to the present time)."""
        x = np.array(self._x)
        v = np.array(self._v)
        x += v * (self.time - np.array(self._t_last))[:, None]
        x, images = self.box.wrap(x, np.array(self._images))
        pairs = [(i, j) for i, ps in enumerate(self._partners) for j in ps if i < j]
        return State(
            x, v, self._length, images, pairs, self.time, self.events, self._ruptures, self.dissipated_energy(),
        )

    @property
    def step(self) -> int:
        return self.events

    def rupture_count(self) -> int:
        """Bridges ruptured since the run's origin (the source's, for a continuation)."""
        return self._ruptures

    def dissipated_energy(self) -> float:
        """Energy dissipated since the run's origin [dE]: dE per rupture plus the cores' losses (e < 1)."""
        return self._rupture_energy * self._ruptures + self._core_losses

    def kinetic_energy(self) -> float:
        v = np.array(self._v)
        return 0.5 * MASS * float(np.einsum("ij,ij->", v, v))

    def observables(self) -> dict[str, float]:
        """Scalar observables at the present time (see `wetmd.simulation`)."""
        return {
            "kinetic_energy": self.kinetic_energy(),
            "potential_energy": 0.0,
            "dissipated_energy": self.dissipated_energy(),
            "bridge_count": sum(len(p) for p in self._partners) // 2,
            "rupture_count": self.rupture_count(),
            "events": self.events,
            "events_per_second": self.events / self.wall_time if self.wall_time > 0 else 0.0,
        }

    guard_advice = ("the event-driven engine is exact to rounding, so no key of the scene mends this: a state "
                    "that breaks its invariants (see EventDrivenEngine.validate) or a defect to report")
    """What a tripped guard tells the user (`wetmd.simulation.Engine`)."""

    def metadata(self) -> dict:
        """The device and the scene's resolved model, field by field (`EDModel.metadata`)."""
        return {"device": "python", "cell_width": self._cell_width, **self.model.metadata()}

    def validate(self) -> list[str]:
        """Invariants of the model at the present time; returns the violations found (empty if clean).

        Checks: no pair closer than d, every bridged pair within d_c, and in the thick
        film every pair within d_c bridged (all to a relative rounding tolerance), and
        the energy bookkeeping.
        """
        state = self.state()
        problems = []
        close = self.box.pairs_within(state.positions, DIAMETER * (1 - OVERLAP_TOLERANCE))
        if len(close):
            problems.append(f"{len(close)} overlapping pair(s), e.g. {close[0].tolist()}")
        if len(state.bridges):
            dr = self.box.minimum_image(state.positions[state.bridges[:, 1]] - state.positions[state.bridges[:, 0]])
            far = np.linalg.norm(dr, axis=1) > self._dc * (1 + OVERLAP_TOLERANCE)
            if far.any():
                problems.append(f"{int(far.sum())} bridged pair(s) beyond d_c, e.g. {state.bridges[far][0].tolist()}")
        if self._thick:
            inside = self.box.pairs_within(state.positions, self._dc * (1 - OVERLAP_TOLERANCE))
            bridged = {tuple(p) for p in state.bridges.tolist()}
            loose = [p for p in inside.tolist() if tuple(sorted(p)) not in bridged]
            if loose:
                problems.append(f"{len(loose)} unbridged pair(s) inside d_c (thick film), e.g. {loose[0]}")
        if self._walls:
            z = state.positions[:, 2]
            tol = OVERLAP_TOLERANCE * self._length
            if (z < self.box.wall_low - tol).any() or (z > self.box.wall_high + tol).any():
                problems.append("particle(s) beyond the walls")
        error = abs(self.energy_error())
        if error > EVENT_DRIVEN_ENERGY_TOLERANCE:
            problems.append(f"energy bookkeeping off by {error:.3g} (relative)")
        return problems

    def energy_error(self) -> float:
        """(E_kin + E_diss - E_initial) / E_initial, rounding only."""
        return (self.kinetic_energy() + self.dissipated_energy() - self._initial_energy) / self._initial_energy
