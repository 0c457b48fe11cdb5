"""The box: a cube of edge L, periodic in x and y, periodic or walled in z.

The host side's geometry lives here: minimum-image displacements (arrays, and the
scalar form the event-driven engine uses per event), wrapping and the wall positions.
The MD kernels fold with the same convention on the device (`wetmd.kernels.geometry`);
the event-driven engine's hot loop inlines the scalar form (a call per pair would
cost a third of its time). Walls are flat and elastic; a particle centre reflects at z = d/2
and z = L - d/2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import Scene
from .units import DIAMETER


@dataclass(frozen=True)
class Box:
    """Cubic box of edge `length` [d]; `periodic_z` False means elastic walls in z."""

    length: float
    periodic_z: bool = False

    @classmethod
    def of(cls, scene: Scene) -> "Box":
        return cls(scene.box_length, scene.periodic_z)

    @property
    def periodic(self) -> np.ndarray:
        """Periodicity per axis, shape (3,) bool."""
        return np.array([True, True, self.periodic_z])

    @property
    def boundary(self) -> list[str]:
        """H5MD boundary attribute: 'periodic' or 'none' per axis."""
        return ["periodic" if p else "none" for p in self.periodic]

    @property
    def wall_low(self) -> float:
        return DIAMETER / 2.0

    @property
    def wall_high(self) -> float:
        return self.length - DIAMETER / 2.0

    def minimum_image(self, delta: np.ndarray) -> np.ndarray:
        """Displacements [d], shape (..., 3), folded to the nearest periodic image."""
        delta = np.array(delta, dtype=np.float64)
        axes = self.periodic
        delta[..., axes] -= self.length * np.round(delta[..., axes] / self.length)
        return delta

    def nearest_image(self, dx: float, dy: float, dz: float) -> tuple[float, float, float]:
        """One displacement [d] as three floats, folded like `minimum_image` (the scalar form,
        for the event-driven engine's per-event arithmetic)."""
        length = self.length
        dx -= length * round(dx / length)
        dy -= length * round(dy / length)
        if self.periodic_z:
            dz -= length * round(dz / length)
        return dx, dy, dz

    def wrap(self, positions: np.ndarray, images: np.ndarray | None = None):
        """Positions folded into [0, L) on periodic axes; returns (positions, images)."""
        positions = np.array(positions, dtype=np.float64)
        images = np.zeros(positions.shape, dtype=np.int64) if images is None else np.array(images, dtype=np.int64)
        shift = np.floor(positions / self.length).astype(np.int64)
        shift[..., ~self.periodic] = 0
        positions -= shift * self.length
        # floor can leave x == L after rounding
        positions[..., self.periodic] = np.where(
            positions[..., self.periodic] >= self.length, 0.0, positions[..., self.periodic]
        )
        return positions, images + shift

    def kdtree_boxsize(self) -> np.ndarray:
        """`scipy.spatial.cKDTree` boxsize: periodic axes L, a walled z axis made non-periodic."""
        return np.array([self.length, self.length, self.length if self.periodic_z else 3.0 * self.length])

    def pairs_within(self, positions: np.ndarray, distance: float) -> np.ndarray:
        """All pairs (i < j) closer than `distance` [d], shape (P, 2), by a periodic k-d tree."""
        from scipy.spatial import cKDTree

        pts = np.array(positions, dtype=np.float64)
        pts[:, self.periodic] %= self.length
        tree = cKDTree(pts, boxsize=self.kdtree_boxsize())
        return tree.query_pairs(distance, output_type="ndarray").astype(np.int64)
