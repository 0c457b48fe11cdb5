"""Cluster growth after t0: n_cl ~ (t - t*)^(-xi) (docs/model.md; xi about 2 in the paper).

The number of clusters (singles included) falls as a power of the time since an onset
t*. The paper sets the onset, t* = t0 (its Eqs. 26-27): `fit_growth_from` fits xi with
t* given, the primary result. `fit_growth` fits t* with the exponent, a second opinion
(with t* = 0 the local log-log slope is xi t / (t - t*), for t* = 0.9 t0 and xi = 2
about 4.9 over t0..3t0). The fit window: snapshots from t0 on (after it, with t* = t0),
while the largest cluster holds under half of the particles (before percolation and
finite size).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import curve_fit

LARGEST_FRACTION_LIMIT = 0.5
"""Snapshots whose largest cluster holds this fraction of the particles or more are left out."""
ONSET_GAP = 0.05
"""[t0]: with t* given, snapshots less than this after t* are left out. A snapshot scheduled
at t0 lies there to rounding (the run's t0 and the analysis' differ in the seventh digit):
its log(t - t*) of about -9 outweighed every other point and pulled xi from about 1 to
0.24 in N = 4096 runs of validation/structure."""


@dataclass(frozen=True)
class GrowthFit:
    """xi and t* [time] of n_cl = A (t - t*)^(-xi), with xi's 95 % interval and the window;
    `points` the snapshots the fit took (where it is not fitted, the snapshots it had)."""

    xi: float
    t_star: float
    xi_interval: tuple[float, float]
    window: tuple[float, float]
    points: int

    @property
    def fitted(self) -> bool:
        """Whether xi was fitted (NaN where not)."""
        return math.isfinite(self.xi)


NOT_FITTED = GrowthFit(math.nan, math.nan, (math.nan, math.nan), (math.nan, math.nan), 0)


def _window(times, cluster_count, t0: float, largest_fraction, after: bool):
    """The snapshots of the fit window: (times, counts)."""
    times = np.asarray(times, dtype=float)
    counts = np.asarray(cluster_count, dtype=float)
    if math.isfinite(t0):
        use = ((times > t0) if after else (times >= t0)) & (counts > 0)
    else:
        use = times > 0
    if largest_fraction is not None:
        use &= np.asarray(largest_fraction, dtype=float) < LARGEST_FRACTION_LIMIT
    return times[use], counts[use]


def _after_onset(times, cluster_count, t0: float, t_star: float, largest_fraction):
    """The window's snapshots (`_window`) from ONSET_GAP t0 after the onset `t_star` on: (times, counts)."""
    t, n = _window(times, cluster_count, t0, largest_fraction, after=True)
    later = t >= t_star + ONSET_GAP * t0
    return t[later], n[later]


def fit_growth_from(times, cluster_count, t0: float, t_star: float, largest_fraction=None) -> GrowthFit:
    """xi of log n_cl = log A - xi log(t - t*) with the onset `t_star` [time] given (the
    paper's t* = t0), by least squares over the window's snapshots from ONSET_GAP t0 after
    t_star on; the interval is xi +- 1.96 of its standard error. `NOT_FITTED` with fewer
    than five."""
    t, n = _after_onset(times, cluster_count, t0, t_star, largest_fraction)
    return _fit_from_onset(t, n, t_star)


SCALING_START = 2.0
"""[t0]: where the scaling regime of the cluster growth begins, the fit of
`fit_growth_scaling` (the paper's Fig. 12 inset reads the slope after the onset, before
the gel point)."""


def fit_growth_scaling(times, cluster_count, t0: float, end: float | None, largest_fraction=None) -> GrowthFit:
    """xi with t* = t0 over the scaling regime only: the snapshots `fit_growth_from` takes
    with t* = t0, from SCALING_START t0 on and before `end` [time] (the percolation time;
    None: the run's end), the paper's reading of the exponent; not fitted with fewer than
    five there. The fit from t0 on (`fit_growth_from`) also takes the onset's shallower slope."""
    t, n = _after_onset(times, cluster_count, t0, t0, largest_fraction)
    keep = (t >= SCALING_START * t0) & ((t < end) if end is not None else True)
    return _fit_from_onset(t[keep], n[keep], t0)


def _fit_from_onset(t, n, t_star: float) -> GrowthFit:
    """Least squares of log n = log A - xi log(t - t*) over the snapshots (t, n) [time];
    `NOT_FITTED`, with the count of snapshots it had, with fewer than five."""
    if len(t) < 5 or not math.isfinite(t_star):
        return replace(NOT_FITTED, points=len(t))
    (slope, _), cov = np.polyfit(np.log(t - t_star), np.log(n), 1, cov=True)
    error = math.sqrt(cov[0, 0]) if np.isfinite(cov[0, 0]) else math.nan
    xi = -float(slope)
    return GrowthFit(xi, float(t_star), (xi - 1.96 * error, xi + 1.96 * error), (float(t.min()), float(t.max())),
                     int(len(t)))


def growth_octaves(times, cluster_count, t0: float, t_star: float, largest_fraction=None) -> list:
    """The local xi with the onset `t_star` given: the least-squares slope of log n_cl against
    log(t - t*) over each octave of t - t*, [ONSET_GAP, 2 ONSET_GAP) t0, [2, 4) ONSET_GAP t0,
    ..., within the window of `fit_growth_from`, as [[t_from, t_to, xi], ...] [time] (t_from,
    t_to the octave's first and last snapshot; octaves of fewer than two snapshots left out).
    A power law from t* gives the same xi in every octave; a slope that grows with t says over
    which window a fit reaches a given xi."""
    t, n = _after_onset(times, cluster_count, t0, t_star, largest_fraction)
    if not len(t) or not math.isfinite(t_star):
        return []
    octave = np.floor(np.log2((t - t_star) / (ONSET_GAP * t0)) + 1e-3).astype(int)  # a snapshot on an edge to rounding
    out = []
    for k in np.unique(octave):
        inside = octave == k
        if inside.sum() >= 2:
            slope = np.polyfit(np.log(t[inside] - t_star), np.log(n[inside]), 1)[0]
            out.append([float(t[inside].min()), float(t[inside].max()), -float(slope)])
    return out


def fit_growth(times, cluster_count, t0: float, largest_fraction=None) -> GrowthFit:
    """Least squares of log n_cl = log A - xi log(t - t*) over the window (module doc).

    t* is bounded to [0, first time of the window); the interval is xi +- 1.96 of its
    standard error from the fit's covariance. `NOT_FITTED` (NaNs) with fewer than five
    snapshots in the window or a fit that does not converge.
    """
    t, n = _window(times, cluster_count, t0, largest_fraction, after=False)
    if len(t) < 5:
        return NOT_FITTED
    first = float(t.min())

    def model(x, log_a, xi, t_star):
        return log_a - xi * np.log(x - t_star)

    start_star = 0.5 * first
    start_xi = -np.polyfit(np.log(t - start_star), np.log(n), 1)[0]
    try:
        (log_a, xi, t_star), cov, *_ = curve_fit(
            model, t, np.log(n), p0=(np.log(n[0]) + start_xi * np.log(first - start_star), start_xi, start_star),
            bounds=([-np.inf, 0.0, 0.0], [np.inf, 20.0, first * (1 - 1e-6)]), full_output=True)
    except (RuntimeError, ValueError):
        return NOT_FITTED
    error = math.sqrt(cov[1, 1]) if np.isfinite(cov[1, 1]) else math.nan
    return GrowthFit(float(xi), float(t_star), (float(xi - 1.96 * error), float(xi + 1.96 * error)),
                     (first, float(t.max())), int(len(t)))


class GrowthFits:
    """The readings of one run's cluster growth n_cl(t); call `compute`, then read.

    Args:
        t0: t0 of the early law [time] (NaN for a dry gas: nothing is fitted).

    Results, each a `GrowthFit`: `onset` with t* = t0 over every snapshot after it (the
    paper's method, `fit_growth_from`), `scaling` with t* = t0 from SCALING_START t0 to the
    percolation time (the paper's reading, `fit_growth_scaling`) and `free` with t* fitted
    (`fit_growth`); `octaves` the local xi with t* = t0 (`growth_octaves`).
    """

    def __init__(self, t0: float):
        self.t0 = t0

    def compute(self, times, cluster_count, largest_fraction, percolation_time: float | None) -> "GrowthFits":
        t0 = self.t0
        self.onset = fit_growth_from(times, cluster_count, t0, t0, largest_fraction)
        self.scaling = fit_growth_scaling(times, cluster_count, t0, percolation_time, largest_fraction)
        self.free = fit_growth(times, cluster_count, t0, largest_fraction)
        self.octaves = growth_octaves(times, cluster_count, t0, t0, largest_fraction)
        return self


COLLAPSE_BINS = 12
"""Log bins of the collapse measure, over m / m_bar in [10^-1.5, 10^1.5] and m in [1, N]."""
COLLAPSE_MIN_CLUSTERS = 5
"""A bin enters the collapse measure for a snapshot only with this many clusters in it
(fewer: the counting noise, not the shape, would set the scatter)."""


def binned_distribution(nm, bounds, n_particles: int):
    """N_m per unit mass over N in the mass bins [bounds[b], bounds[b + 1]): (bin, m, density)
    per bin holding at least COLLAPSE_MIN_CLUSTERS clusters, m the geometric middle of its
    integer masses. nm: counts indexed by mass."""
    nm = np.asarray(nm, dtype=float)
    out = []
    for b in range(len(bounds) - 1):
        low, high = max(1, math.ceil(bounds[b])), min(len(nm), math.ceil(bounds[b + 1]))
        if high > low and nm[low:high].sum() >= COLLAPSE_MIN_CLUSTERS:
            out.append((b, math.sqrt(low * (high - 1)), float(nm[low:high].sum()) / (high - low) / n_particles))
    return out


def collapse_quality(distributions, mean_masses, n_particles: int) -> float:
    """How well the size distributions N_m(t) collapse on the scaling form: the scatter of
    log10(N_m m^2 / N) across snapshots against m / m_bar, over the same scatter of
    log10(N_m / N) against m (unscaled), N_m per unit mass in log bins
    (`binned_distribution`). Each scatter is the standard deviation across snapshots in a
    bin, averaged over the bins that three or more snapshots reach. 0: a perfect
    collapse; about 1 or more: no better than not scaling. NaN with fewer than three
    snapshots.

    distributions: N_m per snapshot (index m, counts); mean_masses: m_bar per snapshot.
    """
    if len(distributions) < 3:
        return math.nan

    def scatter(scaled: bool) -> float:
        edges = (np.linspace(-1.5, 1.5, COLLAPSE_BINS + 1) if scaled
                 else np.linspace(0.0, math.log10(n_particles + 1), COLLAPSE_BINS + 1))
        values = [[] for _ in range(COLLAPSE_BINS)]
        for nm, mbar in zip(distributions, mean_masses):
            bounds = 10.0 ** edges * (mbar if scaled else 1.0)
            for b, m, density in binned_distribution(nm, bounds, n_particles):
                values[b].append(math.log10(density * m**2 if scaled else density))
        spreads = [np.std(v) for v in values if len(v) >= 3]
        return float(np.mean(spreads)) if spreads else math.nan

    collapsed, raw = scatter(True), scatter(False)
    return collapsed / raw if raw > 0 else math.nan
