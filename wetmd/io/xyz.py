"""Extended XYZ export of a run's snapshots, for OVITO and ASE.

One frame per snapshot: the particle count, then a comment line with the cubic
``Lattice`` [d], ``pbc``, ``Time`` [tau] and the ``Properties`` of the columns:

====================  =======================================================
``species:S:1``       ``X``: a neutral placeholder species (ASE gives it mass 1)
``pos:R:3``           wrapped centre positions [d]
``velo:R:3``          velocities [d/tau] (the column OVITO reads as Velocity)
``momenta:R:3``       m v with m = 1 (the column ASE's ``get_velocities`` reads)
``masses:R:1``        1: the particle mass
``radius:R:1``        d / 2
``bridges:I:1``       the particle's bridges in this snapshot
``cluster:I:1``       its cluster (bonded as in `wetmd.analysis.clusters`); 0 is
                      the largest, then by decreasing mass
====================  =======================================================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.clusters import Clusters
from ..scene import DIAMETER, MASS
from .h5md import RunFile

SPECIES = "X"
PROPERTIES = "species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1:bridges:I:1:cluster:I:1"


def export_xyz(path: str | Path, target: str | Path, overwrite: bool = False) -> int:
    """Write every snapshot of the run file `path` to `target`; returns the frame count.

    Raises `FileExistsError` if `target` exists and `overwrite` is false.
    """
    target = Path(target)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{str(target)!r} exists; pass --force to overwrite it")
    with RunFile(path) as run:
        count = run.snapshot_count
        box = run.box()
        scene = run.scene
        rupture_energy = scene.rupture_energy if scene is not None else 1.0
        pbc = " ".join("T" if p else "F" for p in box.periodic)
        edge = box.length
        with open(target, "w") as out:
            for k in range(count):
                state = run.snapshot(k)
                n = state.n_particles
                bridges = np.bincount(state.bridges.reshape(-1), minlength=n)
                clusters = Clusters(box, rupture_energy).compute(state)
                out.write(f"{n}\n")
                out.write(f'Lattice="{edge} 0 0 0 {edge} 0 0 0 {edge}" Properties={PROPERTIES} '
                          f'Time={state.time:.10g} pbc="{pbc}"\n')
                numbers = np.column_stack([state.positions, state.velocities, MASS * state.velocities,
                                           np.full(n, MASS), np.full(n, DIAMETER / 2)])
                cluster = _ranked(clusters.labels, clusters.masses)
                for row, b, c in zip(numbers, bridges, cluster):
                    out.write(f"{SPECIES} " + " ".join(f"{value:.10g}" for value in row) + f" {b} {c}\n")
    return count


def _ranked(labels: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Cluster labels renumbered by decreasing mass (ties by the old label): 0 is the largest."""
    order = np.lexsort((np.arange(len(masses)), -masses))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[labels]
