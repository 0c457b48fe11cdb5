"""Clusters of bridged particles (docs/model.md): the graph, its components, their shape.

Two particles are neighbours if they are bridged and their relative kinetic energy
mu |v_i - v_j|^2 / 2 is below dE (so the bridge cannot break). Clusters are the
connected components (`scipy.sparse.csgraph`); singles are clusters of mass 1.

Positions are unwrapped along the bonds (each particle placed at its parent's
unwrapped position plus the minimum-image bond vector, along a spanning forest),
so a cluster cut by the periodic faces keeps its shape; a bond whose two unwrapped
ends differ from its minimum image by a box vector closes a loop around the box:
that cluster percolates. Everything is vectorised: O(N log N).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ..box import Box
from ..scene import MASS
from ..state import State


class Clusters:
    """Cluster decomposition of one state; call `compute`, then read the properties.

    Args:
        box: the simulation box (minimum image, periodicity).
        rupture_energy: dE [energy]; bonds with relative kinetic energy >= dE are not bonds.
    """

    def __init__(self, box: Box, rupture_energy: float):
        self.box = box
        self.rupture_energy = rupture_energy
        self._labels = None

    def compute(self, state: State) -> "Clusters":
        n = state.n_particles
        pairs = state.bridges
        if len(pairs):
            dv = state.velocities[pairs[:, 1]] - state.velocities[pairs[:, 0]]
            kinetic = 0.5 * (MASS / 2.0) * np.einsum("ij,ij->i", dv, dv)
            pairs = pairs[kinetic < self.rupture_energy]
        self.bonds = pairs
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
        self.graph = graph + graph.T
        self.count, self._labels = connected_components(self.graph, directed=False)
        self.masses = np.bincount(self._labels, minlength=self.count)
        self.unwrapped, self.spanning_axes = self._unwrap(state)
        self.state = state
        return self

    def _require(self):
        if self._labels is None:
            raise RuntimeError("Clusters: call compute(state) before reading results")

    @property
    def labels(self) -> np.ndarray:
        """Cluster index of each particle, shape (N,)."""
        self._require()
        return self._labels

    # ------------------------------------------------------------- unwrapping
    def _unwrap(self, state: State):
        """Unwrapped positions along a spanning forest, and per cluster the axes it spans."""
        n = state.n_particles
        labels = self._labels
        # a virtual root joined to one particle of each cluster: one BFS gives the whole forest
        first = np.full(self.count, -1)
        first[labels[::-1]] = np.arange(n)[::-1]
        rows = np.concatenate([self.bonds[:, 0], self.bonds[:, 1], np.full(self.count, n)])
        cols = np.concatenate([self.bonds[:, 1], self.bonds[:, 0], first])
        forest = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n + 1, n + 1)).tocsr()
        _, parent = breadth_first_order(forest, n, directed=True, return_predecessors=True)
        parent = parent[:n]
        offset = np.zeros((n + 1, 3))
        tree = parent != n
        offset[:n][tree] = self.box.minimum_image(state.positions[tree] - state.positions[parent[tree]])
        offset[:n][~tree] = state.positions[~tree]
        # pointer jumping: sum the offsets up to the root in log2(depth) vectorised passes
        up = np.append(parent, n)
        while np.any(up[:n] != n):
            offset = offset + offset[up]
            up = up[up]
        unwrapped = offset[:n]
        spans = np.zeros((self.count, 3), dtype=bool)
        if len(self.bonds):
            i, j = self.bonds[:, 0], self.bonds[:, 1]
            mismatch = unwrapped[j] - unwrapped[i] - self.box.minimum_image(state.positions[j] - state.positions[i])
            wraps = np.abs(mismatch) > 0.5 * self.box.length
            np.logical_or.at(spans, labels[i], wraps)
        return unwrapped, spans

    # ------------------------------------------------------------- sizes
    @property
    def size_distribution(self) -> np.ndarray:
        """N_m: number of clusters of mass m, index m (N_0 = 0)."""
        self._require()
        return np.bincount(self.masses)

    @property
    def mean_mass(self) -> float:
        """m_bar = sum m^2 N_m / sum m N_m."""
        self._require()
        return float(np.sum(self.masses.astype(float) ** 2) / np.sum(self.masses))

    @property
    def largest(self) -> int:
        """Index of the largest cluster."""
        self._require()
        return int(np.argmax(self.masses))

    @property
    def largest_fraction(self) -> float:
        return float(self.masses.max() / len(self._labels))

    @property
    def percolating(self) -> np.ndarray:
        """Per cluster: True if it wraps around the box along some periodic axis."""
        self._require()
        return self.spanning_axes.any(axis=1)

    # ------------------------------------------------------------- shape
    def centres_of_mass(self) -> np.ndarray:
        """Unwrapped centre of mass of each cluster [d], shape (count, 3)."""
        self._require()
        sums = np.stack([np.bincount(self._labels, self.unwrapped[:, k], self.count) for k in range(3)], axis=1)
        return sums / self.masses[:, None]

    def radius_of_gyration(self) -> np.ndarray:
        """r_g = sqrt((1/m) sum |r_i - r_cm|^2) per cluster [d] (0 for singles)."""
        rel = self.unwrapped - self.centres_of_mass()[self._labels]
        return np.sqrt(np.bincount(self._labels, np.einsum("ij,ij->i", rel, rel), self.count) / self.masses)

    def coordination(self) -> np.ndarray:
        """Number of neighbours (bonds) of each particle, shape (N,)."""
        self._require()
        return np.diff(self.graph.indptr)


def fractal_dimension(masses, radii, min_mass: int = 3) -> float:
    """D_f from r_g ~ m^(1/D_f): least-squares slope of log r_g against log m.

    Clusters of mass >= `min_mass` (percolating ones excluded by the caller). NaN if
    fewer than two distinct masses.
    """
    return fractal_fit(masses, radii, min_mass)[0]


def fractal_fit(masses, radii, min_mass: int = 3) -> tuple[float, float]:
    """(D_f, log prefactor) of log r_g = log A + log m / D_f over clusters of mass >= `min_mass`."""
    masses = np.asarray(masses, dtype=float)
    radii = np.asarray(radii, dtype=float)
    use = (masses >= min_mass) & (radii > 0)
    if len(np.unique(masses[use])) < 2:
        return float("nan"), float("nan")
    slope, intercept = np.polyfit(np.log(masses[use]), np.log(radii[use]), 1)
    return float(1.0 / slope), float(intercept)


def fractal_dimension_interval(masses, radii, min_mass: int = 3, resamples: int = 400, seed: int = 0,
                               level: float = 0.95) -> tuple[float, float]:
    """Bootstrap interval of `fractal_dimension` over clusters: the (1 -/+ level)/2 quantiles
    of D_f refitted on `resamples` resamplings of the clusters with replacement; NaNs if
    the fit itself is undefined."""
    masses = np.asarray(masses, dtype=float)
    radii = np.asarray(radii, dtype=float)
    keep = (masses >= min_mass) & (radii > 0)
    masses, radii = masses[keep], radii[keep]
    if len(np.unique(masses)) < 2:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(resamples):
        pick = rng.integers(0, len(masses), len(masses))
        value = fractal_dimension(masses[pick], radii[pick], min_mass)
        if np.isfinite(value) and value > 0:
            draws.append(value)
    if len(draws) < resamples // 2:
        return float("nan"), float("nan")
    low, high = np.quantile(draws, [(1 - level) / 2, (1 + level) / 2])
    return float(low), float(high)
