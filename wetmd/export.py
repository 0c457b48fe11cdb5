"""Extended XYZ export of a run's snapshots, for OVITO and ASE, written by ASE's writer.

One frame per snapshot: the particle count, then a comment line with the cubic
``Lattice`` [d], ``pbc``, ``Time`` [tau] and the ``Properties`` of the columns:

====================  =======================================================
``species:S:1``       ``X``: a neutral placeholder species
``pos:R:3``           wrapped centre positions [d]
``masses:R:1``        1: the particle mass
``momenta:R:3``       m v with m = 1 (what ASE's ``get_velocities`` reads)
``velo:R:3``          velocities [d/tau] (the column OVITO reads as Velocity)
``radius:R:1``        d / 2
``bridges:I:1``       the particle's bridges in this snapshot
``cluster:I:1``       its cluster (bonded as in `wetmd.analysis.clusters`); 0 is
                      the largest, then by decreasing mass
====================  =======================================================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .analysis.clusters import Clusters
from .io.h5md import RunFile
from .units import DIAMETER, MASS

SPECIES = "X"


def export_xyz(path: str | Path, target: str | Path, overwrite: bool = False) -> int:
    """Write every snapshot of the run file `path` to `target`; returns the frame count.

    Raises `FileExistsError` if `target` exists and `overwrite` is false, `ValueError`
    if its folder does not exist.
    """
    from ase import Atoms
    from ase.io import write

    target = Path(target)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{str(target)!r} exists; pass --force to overwrite it")
    if not target.parent.is_dir():
        raise ValueError(f"--xyz {str(target)!r}: the folder {str(target.parent)!r} does not exist; make it first, "
                         "or name a file in an existing folder")
    frames = []
    with RunFile(path) as run:
        box = run.box()
        scene = run.scene
        clusters = Clusters(box, scene.rupture_energy if scene is not None else 1.0)
        for k in range(run.snapshot_count):
            state = run.snapshot(k)
            n = state.n_particles
            atoms = Atoms(SPECIES * n if n < 2 else f"{SPECIES}{n}", positions=state.positions,
                          cell=[box.length] * 3, pbc=box.periodic, masses=np.full(n, MASS))
            atoms.set_velocities(state.velocities)
            atoms.arrays["velo"] = state.velocities.copy()
            atoms.arrays["radius"] = np.full(n, DIAMETER / 2)
            atoms.arrays["bridges"] = np.bincount(state.bridges.reshape(-1), minlength=n)
            found = clusters.compute(state)
            atoms.arrays["cluster"] = _ranked(found.labels, found.masses)
            atoms.info["Time"] = state.time
            frames.append(atoms)
    write(target, frames, format="extxyz")
    return len(frames)


def _ranked(labels: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Cluster labels renumbered by decreasing mass (ties by the old label): 0 is the largest."""
    order = np.lexsort((np.arange(len(masses)), -masses))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[labels]
