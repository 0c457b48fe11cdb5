"""Structure of the largest cluster: partial clusters by neighbour shells, box counting.

* Partial clusters (Fig. 13): from a random particle of the cluster, the particles
  reached in at most i bond steps form a partial cluster of mass m(i) and radius of
  gyration r_g(i), unwrapped from that particle along the bonds; averaged over many
  starts, r_g(m) gives D_f at small and at large m (the paper: 2 and 3).
* Box counting (Figs. 15, 16): the number of boxes of edge l that hold a particle
  centre, N_box ~ l^-D, fitted between its saturations (`box_counting_fit`): below
  about d every centre has a box of its own (N_box = M, slope 0, which pulled D low),
  and at the largest boxes the cluster lies in a few (N_box -> 1). In between, a
  cluster that spans the box is sheet-like (D about 2) below a crossover length and
  fills every box above it (N_box = (L / l)^3, D = 3): the two-regime fit finds both
  and the crossover.
Both dimensions come from `two_regime_fit`: two straight lines in log-log joined at
the crossover that fits best.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

from .clusters import Clusters, unwrap_tree


def partial_clusters(clusters: Clusters, cluster: int, starts: int, rng: np.random.Generator):
    """Mean r_g [d] of the partial clusters against their mean mass, over `starts` seeds.

    Each partial cluster is unwrapped from its own seed along the bonds of a
    breadth-first tree (each particle at its parent's position plus the minimum-image
    bond vector), so in a cluster that wraps around the box a partial cluster larger than
    the box keeps growing on the periodic network instead of folding back onto the
    cluster's one global unwrapping.

    Returns (mass, radius): arrays over the shell index i = 0, 1, ... up to the largest
    shell reached by every start.
    """
    members = np.flatnonzero(clusters.labels == cluster)
    graph = clusters.graph[members][:, members]
    positions = clusters.state.positions[members]
    seeds = rng.choice(len(members), size=min(starts, len(members)), replace=False)
    curves = []
    for seed in seeds:  # one BFS at a time: memory O(cluster size)
        _, parent = breadth_first_order(graph, seed, directed=False, return_predecessors=True)
        unwrapped, hops = unwrap_tree(clusters.box, positions, np.where(parent < 0, len(members), parent))
        order = np.argsort(hops, kind="stable")
        shell = hops[order]
        depth = int(shell.max())
        x = unwrapped[order]
        cum_x = np.cumsum(x, axis=0)
        cum_x2 = np.cumsum(np.einsum("ij,ij->i", x, x))
        ends = np.searchsorted(shell, np.arange(depth + 1), side="right") - 1
        n = ends + 1.0
        spread = cum_x2[ends] / n - np.einsum("ij,ij->i", cum_x[ends], cum_x[ends]) / n**2
        curves.append((n, np.sqrt(np.maximum(spread, 0.0))))
    depth = min(len(m) for m, _ in curves)
    return (np.mean([m[:depth] for m, _ in curves], axis=0), np.mean([r[:depth] for _, r in curves], axis=0))


def partial_fit_points(mass, radius):
    """The partial clusters the two-regime fit reads: mass 2 or more (a lone sphere has r_g = 0)."""
    mass, radius = np.asarray(mass), np.asarray(radius)
    return (mass >= 2) & (radius > 0)


def box_counting(positions: np.ndarray, length: float, sizes=None):
    """N_box(l): boxes of edge l [d] holding a centre, by default for about 24 sizes from
    d / 2 (below the lower saturation) to L.

    Returns (sizes, counts). Boxes tile the box exactly (l = L / k).
    """
    if sizes is None:
        ks = np.unique(np.round(np.geomspace(1, 2 * length, 24)).astype(int))
        sizes = length / ks
    counts = []
    wrapped = np.mod(positions, length)
    for size in sizes:
        k = max(1, int(round(length / size)))
        cells = np.minimum((wrapped / (length / k)).astype(np.int64), k - 1)
        counts.append(len(np.unique(cells[:, 0] * k * k + cells[:, 1] * k + cells[:, 2])))
    return np.asarray(sizes, dtype=float), np.asarray(counts, dtype=float)


TWO_REGIME_MIN_MASS = 500
"""Fewest particles of the largest cluster for its two-regime fits (box counting, partial
clusters): a smaller cluster spans too few length scales for two power laws and a crossover."""

SATURATION = 0.9
"""Box counts above this fraction of M (the lower saturation) are left out."""
MIN_BOXES = 8
"""Box counts below this are left out (the upper saturation): the cluster then fits in a
few boxes, and the count is the tiling's accident."""


def box_counting_fit(sizes, counts, members: int, length: float, min_points: int = 3):
    """The two-regime fit of N_box(l) (`two_regime_fit`) between the saturations, and that
    window (l_min, l_max) [d]: counts below SATURATION * `members` and at least
    MIN_BOXES. A window of fewer than 2 * `min_points` sizes gets one slope for both;
    (None, (nan, nan)) with fewer than 2."""
    sizes, counts = np.asarray(sizes, dtype=float), np.asarray(counts, dtype=float)
    inside = (counts < SATURATION * members) & (counts >= MIN_BOXES)
    if inside.sum() < 2:
        return None, (float("nan"), float("nan"))
    fit = two_regime_fit(sizes[inside], counts[inside], min_points)
    return fit, (float(sizes[inside].min()), float(sizes[inside].max()))


@dataclass(frozen=True)
class TwoRegimes:
    """Two power laws y ~ x^slope joined at x = crossover, where the fit is y = at_crossover."""

    slope_small: float
    slope_large: float
    crossover: float
    at_crossover: float

    def __call__(self, x):
        """The fitted broken line at `x`."""
        x = np.asarray(x, dtype=float)
        return self.at_crossover * (x / self.crossover) ** np.where(x < self.crossover, self.slope_small,
                                                                     self.slope_large)


def two_regime_fit(x, y, min_points: int = 3) -> TwoRegimes:
    """Fit log y against log x with two lines meeting at the best break point.

    With fewer than 2 * min_points points, both slopes are the single-line slope.
    """
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    order = np.argsort(lx)
    lx, ly = lx[order], ly[order]
    slope, intercept = np.polyfit(lx, ly, 1) if len(lx) >= 2 else (float("nan"), float("nan"))
    middle = lx[len(lx) // 2] if len(lx) else float("nan")
    best = TwoRegimes(float(slope), float(slope), float(np.exp(middle)), float(np.exp(intercept + slope * middle)))
    best_residual = np.inf
    for k in range(min_points, len(lx) - min_points + 1):
        b = lx[k - 1]
        # continuous broken line: y = a + s1 min(x - b, 0) + s2 max(x - b, 0)
        design = np.stack([np.ones_like(lx), np.minimum(lx - b, 0), np.maximum(lx - b, 0)], axis=1)
        coef, residual, *_ = np.linalg.lstsq(design, ly, rcond=None)
        res = float(residual[0]) if len(residual) else float(np.sum((design @ coef - ly) ** 2))
        if res < best_residual:
            best_residual, best = res, TwoRegimes(float(coef[1]), float(coef[2]), float(np.exp(b)),
                                                  float(np.exp(coef[0])))
    return best


PARTIAL_MIN_MASS = 8
"""Partial clusters are grown only in a largest cluster of at least this many particles."""


class LargestCluster:
    """The structure of a snapshot's largest cluster; call `compute`, then read.

    Args:
        length: the box edge L [d].
        starts: the random members partial clusters are grown from (`partial_clusters`).
        rng: their generator.

    Results: `mass`, its particles; `box_sizes` [d] and `box_counts` (`box_counting`),
    `box_fit` (a `TwoRegimes` of N_box(l), None below TWO_REGIME_MIN_MASS particles) over
    `box_window` (l_min, l_max) [d]; `partial_mass` and `partial_radius` [d] (None below
    PARTIAL_MIN_MASS particles) with their `partial_fit` (a `TwoRegimes` of r_g(m), None
    where not fitted).
    """

    def __init__(self, length: float, starts: int, rng: np.random.Generator):
        self.length, self.starts, self.rng = length, starts, rng

    def compute(self, clusters: Clusters) -> "LargestCluster":
        members = np.flatnonzero(clusters.labels == clusters.largest)
        self.mass = len(members)
        fits = self.mass >= TWO_REGIME_MIN_MASS
        self.box_sizes, self.box_counts = box_counting(clusters.state.positions[members], self.length)
        self.box_fit, self.box_window = (box_counting_fit(self.box_sizes, self.box_counts, self.mass, self.length)
                                         if fits else (None, (None, None)))
        self.partial_mass = self.partial_radius = self.partial_fit = None
        if self.mass >= PARTIAL_MIN_MASS:
            self.partial_mass, self.partial_radius = partial_clusters(clusters, clusters.largest, self.starts, self.rng)
            use = partial_fit_points(self.partial_mass, self.partial_radius)
            if use.sum() >= 2 and fits:
                self.partial_fit = two_regime_fit(self.partial_mass[use], self.partial_radius[use])
        return self

    @property
    def box_dimensions(self) -> tuple[float, float] | None:
        """D below and above the crossover from box counting (N_box ~ l^-D); None where not fitted."""
        return (-self.box_fit.slope_small, -self.box_fit.slope_large) if self.box_fit else None

    @property
    def partial_dimensions(self) -> tuple[float, float] | None:
        """D below and above the crossover from partial clusters (m ~ r_g^D); None where not fitted."""
        return (1 / self.partial_fit.slope_small, 1 / self.partial_fit.slope_large) if self.partial_fit else None
