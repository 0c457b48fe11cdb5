"""Shared test helpers: small scenes and hand-placed few-body states (fixtures live in conftest.py)."""

import numpy as np

from wetmd.initial import fcc_cluster
from wetmd.md.model import MDModel
from wetmd.scene import Scene
from wetmd.state import State

FEW_BODY_PHI = 0.0005
"""Volume fraction of the few-body scenes: N = 2 or 3 in a box of edge ~12.8 d."""


def few_body_scene(n=2, film="thin", boundaries="periodic", **sections):
    """A scene for n hand-placed particles in a big box (no walls unless asked)."""
    data = {
        "system": {"n_particles": n, "volume_fraction": FEW_BODY_PHI, "boundaries": boundaries},
        "capillary": {"film": film},
        "run": {"t_unit": "time", "t_end": 1.0, "sample_interval": 1.0},
    }
    for section, keys in sections.items():
        data.setdefault(section, {}).update(keys)
    return Scene.from_dict(data)


def md_scene(scene, dt_fraction=30, **md):
    """`scene` with `md` keys changed and dt = contact_time / dt_fraction."""
    scene = scene.replace(md=md)
    return scene.replace(md={"dt": MDModel.of(scene).contact_time / dt_fraction})


CLUSTER_BOX = 40.0
"""Edge [d] of the periodic box of `cluster_scene`."""


def cluster_scene(radius, spacing, kinetic_energy, seed, **md):
    """A bridged fcc cluster (`wetmd.initial.fcc_cluster`: sites within `radius` [d],
    nearest neighbours `spacing` [d] apart, total kinetic energy `kinetic_energy`, velocities
    from `seed`) at the centre of a periodic box of edge CLUSTER_BOX, and its scene (times
    in tau, the `md` keys set): (scene, state)."""
    n = fcc_cluster(CLUSTER_BOX, radius, spacing, kinetic_energy, np.random.default_rng(seed)).n_particles
    scene = Scene.from_dict({"system": {"n_particles": n, "boundaries": "periodic",
                                        "volume_fraction": n * np.pi / 6 / CLUSTER_BOX**3},
                             "run": {"t_unit": "time"}, "md": md})
    return scene, fcc_cluster(scene.box_length, radius, spacing, kinetic_energy, np.random.default_rng(seed))


def pair_state(scene, gap, speed, impact=0.0, bridged=False, axis=0):
    """Two particles on a line along `axis` through the box centre, approaching.

    Centres are `gap` [d] apart, relative velocity `speed` [d/time] along the line
    (positive: approaching), offset `impact` [d] sideways (oblique: the normal
    direction then changes as they pass).
    """
    length = scene.box_length
    centre = np.full(3, length / 2)
    e = np.eye(3)[axis]
    side = np.eye(3)[(axis + 1) % 3]
    x = np.array([centre - e * gap / 2 - side * impact / 2, centre + e * gap / 2 + side * impact / 2])
    v = np.array([e * speed / 2, -e * speed / 2])
    return State(x, v, length, bridges=[(0, 1)] if bridged else [])


CLUSTERED_REFERENCE = 64
"""Particles of the test suite's clustered reference state (the product's is 1024)."""


def small_run(n_particles: int, t_end: float, quiet: bool = False, **run) -> list[str]:
    """``wetmd`` arguments for a small, short run of the default scene: N = `n_particles`,
    ``run.t_end`` = `t_end` [t0] and any other ``run.*`` keys given (e.g. snapshots=3)."""
    keys = {"system.n_particles": n_particles, "run.t_end": t_end, **{f"run.{k}": v for k, v in run.items()}}
    return [item for key, value in keys.items() for item in ("--set", f"{key}={value}")] + (["--quiet"] * quiet)


def assignments(arguments: list[str]) -> list[str]:
    """The ``section.key=value`` items of a `small_run` argument list (for `Scene.with_overrides`)."""
    return [item for item in arguments if "=" in item]
