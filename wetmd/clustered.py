"""The clustered reference gas: a state of the paper's gas after t0, made once and cached.

The dilute gas at t = 0 and the clustered gas after t0 cost the MD very differently
(every particle in a cluster has neighbours and bridges), so benchmarks and accuracy
studies need a state of the second kind. `reference_state` runs the event-driven engine
(the reference model) on the reference scene — phi = 1.95 %, T0 = 45 dE, thin film,
d_c = 1.07, periodic, seed 1 — to `age` t0 and caches the state under
``~/.cache/wetmd/clustered`` (``WETMD_STATE_CACHE`` moves it), keyed by what the
event-driven engine reads of the scene (`Scene.read_by`) and the age. `clustered` tiles
it k x k x k times for large N (N = n_ref k^3, bridges across the reference box's faces
joined to the neighbouring copy), so the structure per particle, which sets the cost, is
the reference's.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from .box import Box
from .scene import Scene
from .state import State

REFERENCE_PARTICLES = 1024
"""Particles of the cached reference: 8192 and 65536 are 2^3 and 4^3 copies of it."""
REFERENCE_AGE = 1.5
"""Age of the reference state [t0]."""
PROGRESS_STEPS = 150
"""Stops of the reference run at which its progress is shown (every 0.01 t0 at the default age)."""


def reference_scene(n_particles: int = REFERENCE_PARTICLES, film: str = "thin") -> Scene:
    """The reference gas: the paper's defaults, periodic, seed 1."""
    return Scene.from_dict({"system": {"n_particles": n_particles, "boundaries": "periodic", "seed": 1},
                            "capillary": {"film": film}})


def cache_folder() -> Path:
    return Path(os.environ.get("WETMD_STATE_CACHE", Path.home() / ".cache" / "wetmd" / "clustered"))


def reference_state(scene: Scene, age: float = REFERENCE_AGE, announce=None) -> State:
    """The event-driven state of `scene`'s seeded gas at `age` t0, from the cache or made now.

    Making the default one (N = 1024 to 1.5 t0) takes a few minutes on one core.
    """
    key = hashlib.sha1(f"{json.dumps(scene.read_by('ed'), sort_keys=True)}\nage={age!r}".encode()).hexdigest()[:16]
    path = cache_folder() / f"reference-{scene.n_particles}-{scene['capillary']['film']}-{key}.npz"
    if path.exists():
        saved = np.load(path)
        return State(saved["positions"], saved["velocities"], float(saved["box_length"]), saved["images"],
                     saved["bridges"], float(saved["time"]), int(saved["step"]), int(saved["ruptures"]),
                     float(saved["dissipated"]))
    from .ed import EventDrivenEngine
    from .initial import initial_state
    from .progress import ProgressBar

    if announce:
        announce(f"wetmd: making the clustered reference state (N = {scene.n_particles}, event-driven to "
                 f"{age:g} t0, once; a few minutes), cached in {path.parent}/")
    engine = EventDrivenEngine(scene, initial_state(scene))
    end = age * scene.t0
    bar = ProgressBar(end, 0.0, enabled=announce is not None)
    try:
        for k in range(1, PROGRESS_STEPS + 1):
            engine.advance_to(end * k / PROGRESS_STEPS)
            temperature = 2.0 * engine.kinetic_energy() / (3.0 * scene.n_particles)
            bar.update(engine.time, f"T/T0={temperature / scene['system']['temperature']:.4f}",
                       final=k == PROGRESS_STEPS)
    finally:
        bar.close()
    state = engine.state()
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".partial.npz")
    np.savez(partial, positions=state.positions, velocities=state.velocities, box_length=state.box_length,
             images=state.images, bridges=state.bridges, time=state.time, step=state.step, ruptures=state.ruptures,
             dissipated=state.dissipated)
    partial.replace(path)
    return state


def replicate(state: State, scene: Scene, copies: int) -> tuple[Scene, State]:
    """`state` tiled `copies`^3 times in a box `copies` times larger (same phi); returns the
    scene of the large box and its state. A bridge that crosses a periodic face of the small
    box joins the particle to its partner's copy on the other side."""
    box = Box.of(scene)
    if not bool(box.periodic_z):
        raise ValueError("replicate: the state must be periodic in all three directions")
    n, length = state.n_particles, box.length
    positions, _ = box.wrap(state.positions)
    cells = np.array([(a, b, c) for a in range(copies) for b in range(copies) for c in range(copies)])
    big = scene.replace(system={"n_particles": n * copies**3})
    tiled = (positions[None, :, :] + length * cells[:, None, :]).reshape(-1, 3)
    velocities = np.tile(state.velocities, (len(cells), 1))
    pairs = np.zeros((0, 2), dtype=np.int64)
    if len(state.bridges):
        i, j = state.bridges[:, 0], state.bridges[:, 1]
        near = positions[i] + box.minimum_image(positions[j] - positions[i])  # j's image next to i
        shift = np.rint((near - positions[j]) / length).astype(np.int64)  # in small boxes
        index = lambda cell: (cell[..., 0] * copies + cell[..., 1]) * copies + cell[..., 2]  # noqa: E731
        partner_cells = (cells[:, None, :] + shift[None, :, :]) % copies
        first = index(cells)[:, None] * n + i[None, :]
        second = index(partner_cells) * n + j[None, :]
        pairs = np.stack([first.ravel(), second.ravel()], axis=1)
    big_state = State(tiled, velocities, big.box_length, bridges=pairs, time=state.time, step=state.step,
                      ruptures=state.ruptures * copies**3, dissipated=state.dissipated * copies**3)
    return big, big_state


def clustered_size(n: int, reference: int = REFERENCE_PARTICLES) -> int:
    """The size nearest to `n` (in log) that tiles the reference: reference * k^3, k >= 1."""
    k = max(1, round((n / reference) ** (1.0 / 3.0)))
    return reference * k**3


def clustered(n: int, reference: int = REFERENCE_PARTICLES, film: str = "thin", age: float = REFERENCE_AGE,
              announce=None) -> tuple[Scene, State]:
    """(scene, state) of the clustered reference gas with `n` = reference * k^3 particles."""
    copies = round((n / reference) ** (1.0 / 3.0))
    if copies < 1 or reference * copies**3 != n:
        raise ValueError(f"clustered state of {n} particles: allowed are {reference} k^3 (e.g. "
                         f"{', '.join(str(reference * k**3) for k in range(1, 5))}); "
                         f"the nearest is {clustered_size(n, reference)}")
    scene = reference_scene(reference, film)
    state = reference_state(scene, age, announce)
    if copies == 1:
        return scene, state
    return replicate(state, scene, copies)

