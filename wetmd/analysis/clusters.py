"""Clusters of bridged particles (docs/model.md): the graph, its components, their shape.

Two particles are neighbours if they are bridged and their relative kinetic energy
mu |v_i - v_j|^2 / 2 is below dE (the paper's criterion: the bridge cannot break).
It counts the tangential motion too, so a bridged pair that rotates fast but whose
radial energy mu (v_ij . n)^2 / 2 is below dE — bound, since rotation alone does not
stretch a bridge to d_c at once — is left out; `bound_left_out` counts those pairs. Clusters are the
connected components (`scipy.sparse.csgraph`); singles are clusters of mass 1.

Positions are unwrapped along the bonds (each particle placed at its parent's
unwrapped position plus the minimum-image bond vector, along a spanning forest),
so a cluster cut by the periodic faces keeps its shape; a bond whose two unwrapped
ends differ from its minimum image by a box vector closes a loop around the box:
that cluster percolates. Everything is vectorised: O(N log N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ..box import Box
from ..state import State
from ..units import DIAMETER, MASS


def unwrap_tree(box: Box, positions: np.ndarray, parent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions [d] unwrapped along a forest, and each particle's depth in it (bond steps).

    `parent[v]` is v's parent, or len(positions) for a root, which keeps its position;
    every other particle sits at its parent's unwrapped position plus the minimum-image
    bond vector. The sums up to the roots take log2(depth) vectorised passes (pointer
    jumping).
    """
    n = len(positions)
    offset = np.zeros((n + 1, 3))
    depth = np.zeros(n + 1, dtype=np.int64)
    tree = parent != n
    offset[:n][tree] = box.minimum_image(positions[tree] - positions[parent[tree]])
    offset[:n][~tree] = positions[~tree]
    depth[:n][tree] = 1
    up = np.append(parent, n)
    while np.any(up[:n] != n):
        offset, depth = offset + offset[up], depth + depth[up]
        up = up[up]
    return offset[:n], depth[:n]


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
        self.bound_left_out = 0
        if len(pairs):
            dv = state.velocities[pairs[:, 1]] - state.velocities[pairs[:, 0]]
            kinetic = 0.5 * (MASS / 2.0) * np.einsum("ij,ij->i", dv, dv)
            dr = self.box.minimum_image(state.positions[pairs[:, 1]] - state.positions[pairs[:, 0]])
            radial = 0.5 * (MASS / 2.0) * np.einsum("ij,ij->i", dv, dr) ** 2 / np.einsum("ij,ij->i", dr, dr)
            self.bound_left_out = int(np.sum((kinetic >= self.rupture_energy) & (radial < self.rupture_energy)))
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
        unwrapped, _ = unwrap_tree(self.box, state.positions, parent[:n])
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

    @property
    def reaches_across(self) -> np.ndarray:
        """Per cluster: True if it percolates, or if its spheres cover the box's width along
        some periodic axis without closing a loop (unwrapped extent of the centres + d >= L):
        a cluster that would join opposite faces of a box with walls."""
        across = (self.extents() + DIAMETER >= self.box.length) & self.box.periodic
        return self.percolating | across.any(axis=1)

    @property
    def joins_walls(self) -> np.ndarray:
        """Per cluster: True if its spheres touch both walls (a box with walls in z: the
        centres' extent in z + d >= L); all False in a periodic box."""
        touching = self.extents()[:, 2] + DIAMETER >= self.box.length
        return touching & (not self.box.periodic_z)

    def extents(self) -> np.ndarray:
        """Extent of each cluster's unwrapped centres along each axis [d], shape (count, 3)."""
        self._require()
        extent = np.zeros((self.count, 3))
        for k in range(3):
            high = np.full(self.count, -np.inf)
            low = np.full(self.count, np.inf)
            np.maximum.at(high, self._labels, self.unwrapped[:, k])
            np.minimum.at(low, self._labels, self.unwrapped[:, k])
            extent[:, k] = high - low
        return extent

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


FRACTAL_MIN_MASS = 10
"""Smallest cluster mass in the r_g(m) fit: below it clusters are a few particles in a
row or a ring, whose r_g follows no power law of m."""
BINS_PER_DECADE = 5
MIN_PER_BIN = 3


@dataclass(frozen=True)
class FractalFit:
    """D_f and log A of r_g = A m^(1/D_f), fitted on bins of log m; the masses the used
    bins span (the fit window) and how many bins."""

    d_f: float
    log_prefactor: float
    window: tuple[float, float]
    bins: int

    @property
    def fitted(self) -> bool:
        """Whether D_f was fitted (NaN where not)."""
        return math.isfinite(self.d_f)


def fractal_fit(masses, radii, min_mass: int = FRACTAL_MIN_MASS, bins_per_decade: int = BINS_PER_DECADE,
                min_per_bin: int = MIN_PER_BIN) -> FractalFit:
    """Fit of log r_g against log m on bins of `bins_per_decade` per decade of m >= `min_mass`:
    the mean log m and mean log r_g of each bin holding at least `min_per_bin` clusters,
    every bin weighing the same, so the many small clusters do not set the slope as they
    would in a fit over clusters. NaNs with fewer than two such bins."""
    masses, radii = np.asarray(masses, dtype=float), np.asarray(radii, dtype=float)
    use = (masses >= min_mass) & (radii > 0)
    lm, lr = np.log10(masses[use]), np.log10(radii[use])
    if not len(lm):
        return FractalFit(math.nan, math.nan, (math.nan, math.nan), 0)
    index = np.floor((lm - math.log10(min_mass)) * bins_per_decade + 1e-9).astype(int)
    counts = np.bincount(index)
    full = np.flatnonzero(counts >= min_per_bin)
    if len(full) < 2:
        return FractalFit(math.nan, math.nan, (math.nan, math.nan), int(len(full)))
    x = np.bincount(index, lm)[full] / counts[full]
    y = np.bincount(index, lr)[full] / counts[full]
    slope, intercept = np.polyfit(x, y, 1)
    inside = np.isin(index, full)
    window = (float(10 ** lm[inside].min()), float(10 ** lm[inside].max()))
    return FractalFit(float(1.0 / slope), float(intercept * math.log(10)), window, int(len(full)))


def fractal_dimension(masses, radii, **binning) -> float:
    """D_f of `fractal_fit` (percolating clusters excluded by the caller)."""
    return fractal_fit(masses, radii, **binning).d_f


def fractal_dimension_interval(masses, radii, groups=None, resamples: int = 400, seed: int = 0,
                               level: float = 0.95, **binning) -> tuple[float, float]:
    """Bootstrap interval of `fractal_dimension`: the (1 -/+ level)/2 quantiles of D_f refitted
    on `resamples` resamplings, first of the groups (snapshots, runs: `groups` labels each
    cluster; one group if None), then of the clusters within each drawn group, both with
    replacement. NaNs if the fit itself is undefined or fails on most resamplings."""
    masses, radii = np.asarray(masses, dtype=float), np.asarray(radii, dtype=float)
    groups = np.zeros(len(masses), dtype=int) if groups is None else np.asarray(groups)
    if not np.isfinite(fractal_dimension(masses, radii, **binning)):
        return float("nan"), float("nan")
    members = [np.flatnonzero(groups == g) for g in np.unique(groups)]
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(resamples):
        chosen = [members[k] for k in rng.integers(0, len(members), len(members))]
        pick = np.concatenate([group[rng.integers(0, len(group), len(group))] for group in chosen])
        value = fractal_dimension(masses[pick], radii[pick], **binning)
        if np.isfinite(value) and value > 0:
            draws.append(value)
    if len(draws) < resamples // 2:
        return float("nan"), float("nan")
    low, high = np.quantile(draws, [(1 - level) / 2, (1 + level) / 2])
    return float(low), float(high)


TREND_WINDOW = 0.5
"""[t0]: the width of the windows of `PooledFractal.trend`."""


class PooledFractal:
    """D_f from r_g(m) over the clusters of several snapshots (percolating ones left out
    by the caller); call `compute`, then read.

    Args:
        t0: t0 of the early law [time], the unit of the trend's windows (NaN: no trend).
        seed: of the bootstrap interval.

    Results: `fit` (`fractal_fit` of the pooled clusters) and its 95 % bootstrap
    `interval` over snapshots, then clusters (`fractal_dimension_interval`; NaNs where
    not fitted); `masses` and `radii` [d] pooled; `snapshots`, how many snapshots of the
    regime they come from (0: a fallback snapshot alone), and `time_window`, their first
    and last time [time] (None with none); `trend`, D_f in successive windows of
    TREND_WINDOW t0 as [[t_from, t_to, D_f], ...] [time], D_f None where a window has too
    few clusters.
    """

    def __init__(self, t0: float, seed: int = 0):
        self.t0, self.seed = t0, seed

    def compute(self, masses: list, radii: list, times: list, fallback: tuple | None = None) -> "PooledFractal":
        """`masses[k]`, `radii[k]` of the clusters of the snapshot at `times[k]`; with no
        snapshot, the clusters of `fallback` (masses, radii), if given, alone."""
        self.snapshots = len(times)
        self.time_window = (min(times), max(times)) if times else None
        self.trend = self._trend(masses, radii, times)
        groups = [np.full(len(m), k) for k, m in enumerate(masses)]
        if not times and fallback is not None:
            masses, radii, groups = [fallback[0]], [fallback[1]], [np.zeros(len(fallback[0]), dtype=int)]
        self.masses = np.concatenate(masses) if masses else np.zeros(0)
        self.radii = np.concatenate(radii) if radii else np.zeros(0)
        labels = np.concatenate(groups) if groups else np.zeros(0, dtype=int)
        self.fit = fractal_fit(self.masses, self.radii)
        self.interval = fractal_dimension_interval(self.masses, self.radii, labels, seed=self.seed)
        return self

    def _trend(self, masses, radii, times) -> list:
        """D_f per window of TREND_WINDOW t0, the last one ending at the last snapshot. A last
        window holding under half the snapshots of the one before it joins that one, so
        that no D_f rests on a lone end snapshot."""
        if not times or not math.isfinite(self.t0):
            return []
        width, windows = TREND_WINDOW * self.t0, []
        start = min(times)
        while start <= max(times):
            inside = [k for k, t in enumerate(times) if start <= t < start + width]
            if inside:
                windows.append([start, start + width, inside])
            start += width
        if len(windows) >= 2 and 2 * len(windows[-1][2]) < len(windows[-2][2]):
            last = windows.pop()
            windows[-1] = [windows[-1][0], last[1], windows[-1][2] + last[2]]
        out = []
        for start, end, inside in windows:
            fit = fractal_fit(np.concatenate([masses[k] for k in inside]), np.concatenate([radii[k] for k in inside]))
            out.append([float(start), float(min(end, max(times))), fit.d_f if fit.fitted else None])
        return out
