"""Cooling curves against the paper's laws (docs/model.md, Eqs. 2-12).

Early: T(t) = T0 (1 - t/t0)^2 while almost every collision ruptures a bridge.
Late: dT/dt = -gamma exp(-dE/T), integrated as
dE * int_{T/dE}^{T_i/dE} exp(1/x) dx = gamma (t - t_i); the integral has the closed
form G(x) = x exp(1/x) - Ei(1/x) with G' = exp(1/x).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import expi

from ..records import finite_or_none


def early_law(t, t_init: float, t0: float) -> np.ndarray:
    """T0 (1 - t/t0)^2 for t <= t0, zero after [energy]."""
    return t_init * np.clip(1.0 - np.asarray(t, dtype=float) / t0, 0.0, None) ** 2


LATE_BELOW = 0.3
"""[dE]: the late law is fitted from the first sample below this temperature on."""

MIN_FIT_SAMPLES = 5
"""Fewest samples in 0 < t <= t_max from which `fit_t0` fits t0."""


def _early(time, t_max: float) -> np.ndarray:
    """The mask of the samples `time` [time] the early fit takes: 0 < t <= t_max."""
    time = np.asarray(time, dtype=float)
    return (time > 0) & (time <= t_max)


def early_samples(time, t_max: float) -> int:
    """How many of the samples `time` [time] the early fit takes: 0 < t <= t_max."""
    return int(np.count_nonzero(_early(time, t_max)))


def fit_t0(time, temperature, t_init: float, t_max: float) -> float:
    """t0 fitted to the early law on samples with t <= t_max [time].

    sqrt(T/T0) = 1 - t/t0 is linear in t through (0, 1): least squares for the slope.

    Raises:
        ValueError: with fewer than `MIN_FIT_SAMPLES` samples in 0 < t <= t_max, or no cooling.
    """
    time = np.asarray(time, dtype=float)
    root = np.sqrt(np.clip(np.asarray(temperature, dtype=float) / t_init, 0.0, None))
    use = _early(time, t_max)
    if use.sum() < MIN_FIT_SAMPLES:
        raise ValueError(f"fit_t0: {use.sum()} sample(s) in 0 < t <= {t_max:.4g}, fewer than {MIN_FIT_SAMPLES}")
    slope = np.sum(time[use] * (root[use] - 1.0)) / np.sum(time[use] ** 2)
    if slope >= 0:
        raise ValueError("fit_t0: the temperature does not decrease; no cooling to fit")
    return -1.0 / slope


def late_primitive(x) -> np.ndarray:
    """G(x) = x exp(1/x) - Ei(1/x), an antiderivative of exp(1/x) (x = T / dE > 0)."""
    x = np.asarray(x, dtype=float)
    return x * np.exp(1.0 / x) - expi(1.0 / x)


def late_law_integral(temperature, t_start_temperature: float, rupture_energy: float) -> np.ndarray:
    """dE * int_{T/dE}^{T_i/dE} exp(1/x) dx [energy]: equals gamma (t - t_i) on the late law."""
    x = np.asarray(temperature, dtype=float) / rupture_energy
    return rupture_energy * (late_primitive(t_start_temperature / rupture_energy) - late_primitive(x))


def fit_gamma(time, temperature, rupture_energy: float, below: float = LATE_BELOW) -> tuple[float, float]:
    """Fit gamma of the late law on the samples after T first drops below `below` dE.

    Returns (gamma [energy/time], t_i [time]); NaN if fewer than 3 late samples.
    """
    window = _late_window(time, temperature, rupture_energy, below, 3)
    if window is None:
        return float("nan"), float("nan")
    t, y, start_time = window
    return float(np.sum(t * y) / np.sum(t * t)), start_time


def _late(temperature, rupture_energy: float, below: float = LATE_BELOW) -> np.ndarray:
    """The mask of the late samples: T < `below` dE."""
    return np.asarray(temperature, dtype=float) < below * rupture_energy


def late_samples(temperature, rupture_energy: float, below: float = LATE_BELOW) -> int:
    """How many samples lie below `below` dE, of which `fit_gamma` needs three."""
    return int(np.count_nonzero(_late(temperature, rupture_energy, below)))


def _late_window(time, temperature, rupture_energy: float, below: float, fewest: int):
    """(t - t_i, the linearised integral, t_i [time]) of the samples from the first with
    T < `below` dE on, or None with fewer than `fewest` of them."""
    time = np.asarray(time, dtype=float)
    temperature = np.asarray(temperature, dtype=float)
    late = np.flatnonzero(_late(temperature, rupture_energy, below))
    if len(late) < fewest:
        return None
    start = late[0]
    y = late_law_integral(temperature[start:], temperature[start], rupture_energy)
    return time[start:] - time[start], y, float(time[start])


def gamma_interval(time, temperature, rupture_energy: float, below: float = LATE_BELOW) -> tuple[float, float]:
    """The 95 % interval of `fit_gamma`'s gamma from one run: gamma +- 1.96 standard errors
    of the slope of the linearised integral against t - t_i (fitted with an intercept, so
    that the first late sample's noise counts), the residuals' correlation from sample to
    sample (lag-1 autocorrelation rho) counted by an effective sample count
    n (1 - rho) / (1 + rho). (NaN, NaN) with fewer than 5 late samples. Seeds give the
    better interval where there are several."""
    window = _late_window(time, temperature, rupture_energy, below, 5)
    if window is None:
        return float("nan"), float("nan")
    t, y, _ = window
    gamma = float(np.sum(t * y) / np.sum(t * t))
    # the slope's error from a fit with an intercept: the first late sample's own noise,
    # which the fit through the origin takes as exact, shifts every y alike
    slope, intercept = np.polyfit(t, y, 1)
    residual = y - (slope * t + intercept)
    denominator = float(np.sum(residual * residual))
    rho = float(np.sum(residual[1:] * residual[:-1]) / denominator) if denominator > 0 else 0.0
    rho = min(max(rho, 0.0), 0.99)
    n_eff = max(3.0, len(t) * (1 - rho) / (1 + rho))
    spread = float(np.sum((t - t.mean()) ** 2))
    error = math.sqrt(denominator / (n_eff - 2) / spread * len(t) / n_eff) if spread > 0 else math.nan
    return gamma - 1.96 * error, gamma + 1.96 * error


def late_law(t, gamma: float, t_start: float, t_start_temperature: float, rupture_energy: float) -> np.ndarray:
    """T(t) on the late law from (t_i, T_i), by inverting the integral numerically [energy]."""
    from scipy.optimize import brentq

    out = []
    for target in gamma * (np.asarray(t, dtype=float) - t_start):
        if target <= 0:
            out.append(t_start_temperature)
            continue
        def f(temp, target=target):
            return late_law_integral(temp, t_start_temperature, rupture_energy) - target

        out.append(brentq(f, 0.02 * rupture_energy, t_start_temperature))  # exp(1/x) overflows below
    return np.array(out)


class CoolingFit:
    """The paper's two cooling laws fitted to one run's T(t); call `compute`, then read.

    Args:
        t_init: T0 [energy].
        rupture_energy: dE [energy]; 0 for a dry gas, which has no late law.
        t0_theory: t0 of the early law from theory [time]; None for a dry gas (no early law).

    Results, None where not fitted: `t0` [time], fitted on 0 < t <= t0_theory / 2, and the
    `early_samples` it had there; `gamma` [energy / time] of the late law with its 95 %
    `gamma_interval` (low, high), `late_start_time` t_i [time] and the `late_samples`
    below LATE_BELOW dE.
    """

    def __init__(self, t_init: float, rupture_energy: float, t0_theory: float | None):
        self.t_init, self.rupture_energy, self.t0_theory = t_init, rupture_energy, t0_theory

    def compute(self, time, temperature) -> "CoolingFit":
        self.t0, self.early_samples = None, None
        if self.t0_theory is not None:
            self.early_samples = early_samples(time, 0.5 * self.t0_theory)
            try:
                self.t0 = fit_t0(time, temperature, self.t_init, 0.5 * self.t0_theory)
            except ValueError:
                pass
        wet = self.rupture_energy > 0
        gamma, start = fit_gamma(time, temperature, self.rupture_energy) if wet else (math.nan, math.nan)
        interval = gamma_interval(time, temperature, self.rupture_energy) if wet else (math.nan, math.nan)
        self.gamma, self.late_start_time = finite_or_none(gamma), finite_or_none(start)
        self.gamma_interval = tuple(finite_or_none(v) for v in interval)
        self.late_samples = late_samples(temperature, self.rupture_energy) if wet else 0
        return self
