"""Paired verdicts: MD minus event-driven from the same initial states, judged on seeds.

Both engines run from each seed's initial state, so the seed-to-seed scatter of the gas
(a few per cent in T at N = 1000) cancels in the paired difference d_k = x_md,k / x_ed,k - 1
of seed k, and what is left is the engines' own difference and its much smaller noise.
The mean of K paired differences has the Student-t 95 % interval
mean +- t_{0.975, K-1} s / K^(1/2), s their standard deviation.

A criterion says "differ" when that interval lies wholly beyond the tolerance (the engines
differ by more than `tolerance`, beyond the noise), "agree" otherwise:

    |mean| - t s / K^(1/2) > tolerance  ->  differ.

Over a time series (T(t) at the shared sample times) two criteria are read
(`series_checks`): the window's mean deviation (each seed's time-mean against the
reference's, then the interval over seeds) and the largest excursion, max over samples of
|mean_i| - t s_i / K^(1/2), each sample against its own paired noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95
"""Confidence level of the intervals."""


@dataclass(frozen=True)
class PairedCheck:
    """One criterion on paired differences: their mean, its interval and the tolerance.

    Attributes:
        name: what is compared (e.g. "T, mean over the window").
        mean: the mean paired difference (relative, or per particle as the caller states).
        low, high: its Student-t `LEVEL` interval (NaN with one seed).
        tolerance: the allowed difference.
        seeds: the number of pairs.
        where: for a time series' largest excursion, the time [t0] where it lies; else None.
    """

    name: str
    mean: float
    low: float
    high: float
    tolerance: float
    seeds: int
    where: float | None = None

    @classmethod
    def from_dict(cls, saved: dict) -> "PairedCheck":
        """The check as `to_dict` wrote it."""
        return cls(saved["name"], saved["mean"], *saved["interval"], saved["tolerance"], saved["seeds"],
                   saved["where_t0"])

    @property
    def beyond(self) -> float:
        """How far the interval lies beyond the tolerance (> 0: differ); -tolerance where it
        holds 0 (or, with one seed, where there is none: `ok` is None then)."""
        return min(abs(self.low), abs(self.high)) - self.tolerance if self.low * self.high > 0 else -self.tolerance

    @property
    def ok(self) -> bool | None:
        """True (agree), False (differ), None (one seed: no interval)."""
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            return None
        return self.beyond <= 0

    def line(self) -> str:
        where = f" at {self.where:.3g} t0" if self.where is not None else ""
        interval = f"[{self.low:+.3g}, {self.high:+.3g}]" if math.isfinite(self.low) else "(no interval: one seed)"
        verdict = {True: "agree", False: "differ", None: "no verdict"}[self.ok]
        return f"{self.name}: {self.mean:+.3g}{where}, {100 * LEVEL:.0f} % interval {interval}, tolerance " \
               f"{self.tolerance:.3g}: {verdict}"

    def to_dict(self) -> dict:
        return {"name": self.name, "mean": self.mean, "interval": [self.low, self.high], "tolerance": self.tolerance,
                "seeds": self.seeds, "where_t0": self.where, "ok": self.ok}


def t_factor(seeds: int, level: float = LEVEL) -> float:
    """Student's t quantile of the two-sided `level` interval on seeds - 1 degrees of freedom
    (4.30 for three seeds, 2.57 for six); NaN for one seed."""
    return float(stats.t.ppf(0.5 + level / 2, seeds - 1)) if seeds > 1 else math.nan


def interval(differences, level: float = LEVEL) -> tuple[float, float, float]:
    """(mean, low, high) of the paired `differences` (one per seed): the Student-t interval."""
    d = np.asarray(differences, dtype=float)
    mean = float(d.mean())
    if len(d) < 2:
        return mean, math.nan, math.nan
    half = t_factor(len(d), level) * float(d.std(ddof=1)) / math.sqrt(len(d))
    return mean, mean - half, mean + half


def sample_intervals(differences) -> tuple[np.ndarray, np.ndarray]:
    """Per sample of `differences` (shape (seeds, samples)): the mean over seeds and the
    half-width of its Student-t `LEVEL` interval (NaN with one seed)."""
    d = np.asarray(differences, dtype=float)
    seeds = len(d)
    if seeds < 2:
        return d.mean(axis=0), np.full(d.shape[1], np.nan)
    return d.mean(axis=0), t_factor(seeds) * d.std(axis=0, ddof=1) / math.sqrt(seeds)


def check(name: str, differences, tolerance: float) -> PairedCheck:
    """The criterion on one paired difference per seed."""
    mean, low, high = interval(differences)
    return PairedCheck(name, mean, low, high, tolerance, len(np.asarray(differences)))


def series_checks(name: str, values, references, times_t0, tolerance: float,
                  excursion_tolerance: float) -> list[PairedCheck]:
    """The two criteria on a paired time series, `values` (the MD's) and `references` (the
    event-driven engine's) of shape (seeds, samples) at `times_t0` [t0]:

    * the window's mean: per seed, the relative deviation of the time-mean value,
      sum values / sum references - 1, against `tolerance`. A cooling gas's early, hot
      samples weigh most, where the pairs' noise is smallest; late samples, a few per cent
      of T0 whose relative noise is ten times larger, would swamp a mean of ratios;
    * the largest excursion: per sample the mean over seeds of values / references - 1 less
      its own interval's half-width, the largest of these against `excursion_tolerance`
      (a late departure that the first criterion does not weigh shows here)."""
    values, references = np.asarray(values, dtype=float), np.asarray(references, dtype=float)
    seeds = len(values)
    mean_check = check(f"{name}, mean over the window", values.sum(axis=1) / references.sum(axis=1) - 1.0, tolerance)
    means, half = sample_intervals(values / references - 1.0)
    k = int(np.nanargmax(np.abs(means) - half)) if seeds > 1 else int(np.argmax(np.abs(means)))
    peak = PairedCheck(f"{name}, largest excursion", float(means[k]), float(means[k] - half[k]),
                       float(means[k] + half[k]), excursion_tolerance, seeds, float(times_t0[k]))
    return [mean_check, peak]


def verdict(checks: list[PairedCheck]) -> tuple[str | None, str]:
    """('agree' | 'differ' | None, why) from the criteria: differ if any differs."""
    if any(c.ok is None for c in checks):
        return None, "no verdict: with one seed there is no interval (use --seeds 3 or more)"
    failed = [c.name for c in checks if not c.ok]
    if failed:
        return "differ", "beyond the tolerance, outside the paired noise: " + "; ".join(failed)
    return "agree", "every paired interval reaches within its tolerance: " + "; ".join(c.name for c in checks)
