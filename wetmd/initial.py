"""Initial states: random non-overlapping packings with Maxwellian velocities.

Positions come from random sequential insertion done in vectorised batches: each
round draws candidates uniformly in the accessible volume, drops those that overlap
an accepted particle (periodic k-d tree) and, of each overlapping pair inside the
batch, the later one. That is O(N log N) and reaches phi = 0.156 for N = 10^6 in
seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .box import Box
from .io.h5md import RunFile, read_initial_state
from .scene import Scene
from .state import State
from .units import DIAMETER, MASS


def random_positions(box: Box, n: int, rng: np.random.Generator, max_rounds: int = 10_000) -> np.ndarray:
    """`n` centres [d], shape (n, 3), at least d apart, inside the accessible box.

    Raises:
        RuntimeError: when insertion stalls (volume fraction too close to jamming).
    """
    low = np.zeros(3)
    high = np.full(3, box.length)
    if not box.periodic_z:
        low[2], high[2] = box.wall_low, box.wall_high
    accepted = np.zeros((0, 3))
    boxsize = box.kdtree_boxsize()
    for _ in range(max_rounds):
        missing = n - len(accepted)
        if missing == 0:
            return accepted
        batch = rng.uniform(low, high, size=(max(2 * missing, 64), 3))
        if len(accepted):
            free = np.isinf(cKDTree(accepted, boxsize=boxsize).query(batch, distance_upper_bound=DIAMETER)[0])
            batch = batch[free]
        if len(batch) > 1:
            pairs = cKDTree(batch, boxsize=boxsize).query_pairs(DIAMETER, output_type="ndarray")
            keep = np.ones(len(batch), dtype=bool)
            keep[pairs.max(axis=1)] = False
            batch = batch[keep]
        accepted = np.concatenate([accepted, batch[:missing]])
    raise RuntimeError(f"random insertion of {n} particles stalled after {max_rounds} rounds; lower volume_fraction")


def maxwellian_velocities(n: int, temperature: float, rng: np.random.Generator) -> np.ndarray:
    """Velocities [d/time], shape (n, 3): Gaussian, zero total momentum, rescaled so that
    T = sum m |v|^2 / (3 n) equals `temperature` exactly."""
    v = rng.normal(0.0, np.sqrt(temperature / MASS), size=(n, 3))
    v -= v.mean(axis=0)
    v *= np.sqrt(temperature / (MASS * np.einsum("ij,ij->", v, v) / (3 * n)))
    return v


def initial_state(scene: Scene) -> State:
    """The seeded random initial state of `scene` (same seed, same state)."""
    rng = np.random.default_rng(scene["system"]["seed"])
    box = Box.of(scene)
    positions = random_positions(box, scene.n_particles, rng)
    velocities = maxwellian_velocities(scene.n_particles, scene["system"]["temperature"], rng)
    return State(positions, velocities, box.length)


def fcc_cluster(box_length: float, radius: float, spacing: float, kinetic_energy: float,
                rng: np.random.Generator) -> State:
    """A bridged cluster at the centre of the box: the face-centred cubic sites (nearest-
    neighbour distance `spacing` [d]) within `radius` [d] of a site, every nearest-neighbour
    pair bridged, random velocities with zero momentum and total kinetic energy
    `kinetic_energy` [energy]. With `spacing` in the force-free part of the bridge range and
    `kinetic_energy` below dE no bridge can rupture: rupture needs dE in one pair."""
    if not DIAMETER <= spacing:
        raise ValueError(f"spacing = {spacing!r}: cores would overlap; allowed is spacing >= {DIAMETER}")
    a = spacing * np.sqrt(2.0)  # cubic cell edge
    k = int(np.ceil(radius / a)) + 1
    corners = np.array([[i, j, l] for i in range(-k, k + 1) for j in range(-k, k + 1) for l in range(-k, k + 1)])
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = (corners[:, None, :] + basis[None, :, :]).reshape(-1, 3) * a
    sites = sites[np.linalg.norm(sites, axis=1) <= radius]
    if len(sites) < 2 or 2 * radius + DIAMETER >= box_length / 2:
        raise ValueError(f"radius = {radius!r}: the cluster needs 2 <= sites and a box wider than 4 radius + 2 d "
                         f"(box length {box_length:.4g})")
    pairs = cKDTree(sites).query_pairs(spacing * 1.001, output_type="ndarray")
    v = rng.normal(size=sites.shape)
    v -= v.mean(axis=0)
    v *= np.sqrt(kinetic_energy / (0.5 * MASS * np.einsum("ij,ij->", v, v)))
    return State(sites + box_length / 2, v, box_length, bridges=pairs)


def hard_sphere_state(state: State, scene: Scene, max_passes: int = 100) -> tuple[State, int, int]:
    """A state of the soft-core MD made fit for the event-driven engine's hard spheres.

    Overlapping cores (r < d, which the MD allows up to ``md.max_overlap``) are moved
    apart symmetrically along their line of centres to contact, velocities unchanged,
    repeated until no pair overlaps (a move can make a new overlap in a cluster).
    Bridges beyond d_c (in the MD's rupture shell: the thick film's lies on
    [d_c, d_c + w]) are ruptured, each counted with its dE. Returns (state, pairs
    moved, bridges ruptured); a state of hard spheres comes back unchanged.

    Raises:
        ValueError: if overlaps remain after `max_passes` passes.
    """
    box = Box.of(scene)
    out = state.copy()
    moved = set()
    contact = DIAMETER * (1.0 + 1e-12)  # a hair beyond d, so rounding leaves no overlap
    for _ in range(max_passes):
        close = box.pairs_within(out.positions, DIAMETER)
        if not len(close):
            break
        dr = box.minimum_image(out.positions[close[:, 1]] - out.positions[close[:, 0]])
        r = np.linalg.norm(dr, axis=1)
        push = 0.5 * (contact - r)[:, None] * dr / r[:, None]
        np.subtract.at(out.positions, close[:, 0], push)
        np.add.at(out.positions, close[:, 1], push)
        if not box.periodic_z:
            out.positions[:, 2] = np.clip(out.positions[:, 2], box.wall_low, box.wall_high)
        moved.update(map(tuple, close.tolist()))
    else:
        raise ValueError(f"cores still overlap after {max_passes} passes of moving them apart")
    out.positions, out.images = box.wrap(out.positions, out.images)
    ruptured = 0
    if len(out.bridges):
        dr = box.minimum_image(out.positions[out.bridges[:, 1]] - out.positions[out.bridges[:, 0]])
        beyond = np.linalg.norm(dr, axis=1) >= scene.rupture_distance
        ruptured = int(beyond.sum())
        out.bridges = out.bridges[~beyond]
        out.ruptures += ruptured
        out.dissipated += ruptured * scene.rupture_energy
    return out, len(moved), ruptured


def snapshot_state(path, scene: Scene, engine: str, index: int = 0) -> tuple[State, int, int]:
    """The state at snapshot `index` of the H5MD file `path` (either engine), made fit to
    start `engine` ('md' or 'ed') on `scene`: the soft MD cores may overlap up to
    ``md.max_overlap``; for the event-driven hard spheres `hard_sphere_state` moves
    overlapping pairs to contact and ruptures bridges beyond d_c. Returns (state, pairs
    moved, bridges ruptured); both counts are 0 for the MD.

    Raises:
        ValueError: when the file does not fit the scene (`read_initial_state`).
    """
    state = read_initial_state(path, scene, index, DIAMETER * (1 - scene["md"]["max_overlap"]))
    if engine == "ed":
        return hard_sphere_state(state, scene)
    return state, 0, 0


SOURCE_KEYS = ("system.n_particles", "system.volume_fraction", "system.boundaries", "system.temperature")
"""The scene keys a run started from another run's snapshot takes from its source unless
the user gives them: the gas the state is (its particles, box and temperature scale)."""


@dataclass(frozen=True)
class Source:
    """What a snapshot of an H5MD file says of the run that starts from it (`wetmd run --initial`).

    Attributes:
        engine: "md" or "ed" for a wetmd run file, None for another program's file.
        time: the snapshot's time [tau].
        settings: the `SOURCE_KEYS` as ``key=value`` assignments (``--set`` syntax):
            N, the volume fraction pi N / (6 L^3) and the boundaries of the snapshot's box,
            and T0: a wetmd run's recorded ``system.temperature`` (its t0 stays the unit
            of the continuation), another program's state its own kinetic temperature
            2 E_kin / (3 N) [dE].
    """

    engine: str | None
    time: float
    settings: tuple[str, ...]

    @classmethod
    def read(cls, path, index: int) -> "Source":
        with RunFile(path) as run:
            engine = run.metadata.get("engine")
            recorded = run.scene
            state = run.snapshot(index)
            box = run.box()
        phi = math.pi * state.n_particles * DIAMETER**3 / (6.0 * box.length**3)
        temperature = recorded["system"]["temperature"] if recorded is not None else state.temperature()
        return cls(engine, state.time, (
            f"system.n_particles={state.n_particles}", f"system.volume_fraction={phi:.12g}",
            f"system.boundaries={'periodic' if box.periodic_z else 'walls-z'}",
            f"system.temperature={temperature:.12g}"))

    def taken(self, given: set[str]) -> list[str]:
        """The settings whose keys are not in `given` (the keys the user's scene or --set name)."""
        return [item for item in self.settings if item.partition("=")[0] not in given]

    def describe(self, taken: list[str]) -> str:
        """One line saying what the run takes from the source, and whence T0 comes."""
        shown = ", ".join(taken)
        if any(item.startswith("system.temperature=") for item in taken):
            origin = "the source run's recorded T0" if self.engine else "the state's own temperature"
            shown += f" (T0: {origin})"
        return shown
