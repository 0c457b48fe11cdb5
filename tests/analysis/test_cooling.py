"""Cooling-law fits recover the parameters of synthetic curves."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from wetmd.analysis.cooling import (
    early_law,
    fit_gamma,
    fit_t0,
    late_law,
    late_law_integral,
    late_primitive,
)


def test_fit_t0_recovers_t0(rng):
    t = np.linspace(0, 100, 60)
    temperature = early_law(t, 45.0, 130.0) * (1 + 0.003 * rng.normal(size=t.size))
    assert fit_t0(t, temperature, 45.0, t_max=65.0) == pytest.approx(130.0, rel=5e-3)


def test_late_primitive_is_an_antiderivative_of_exp_one_over_x():
    exact = quad(lambda x: np.exp(1 / x), 0.1, 0.3)[0]
    assert late_primitive(0.3) - late_primitive(0.1) == pytest.approx(exact, rel=1e-10)


def test_late_law_solves_its_differential_equation():
    """late_law is the solution of dT/dt = -gamma exp(-dE / T) from T(t_start): checked
    against a numerical integration of that equation, not against its own inverse."""
    from scipy.integrate import solve_ivp

    t = np.linspace(0, 5000, 80)
    curve = late_law(t, gamma=0.02, t_start=0.0, t_start_temperature=0.25, rupture_energy=1.0)
    ode = solve_ivp(lambda _, T: -0.02 * np.exp(-1.0 / T), (0.0, 5000.0), [0.25], t_eval=t, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(curve, ode.y[0], rtol=1e-8)
    # the integral that linearises the law, applied to the numerical solution: gamma t
    np.testing.assert_allclose(late_law_integral(ode.y[0], 0.25, 1.0), 0.02 * t, rtol=1e-6, atol=1e-8)


def test_fit_gamma_recovers_gamma():
    t = np.linspace(0, 5000, 80)
    curve = late_law(t, gamma=0.02, t_start=0.0, t_start_temperature=0.25, rupture_energy=1.0)
    gamma, start = fit_gamma(t, curve, 1.0, below=0.3)
    assert gamma == pytest.approx(0.02, rel=1e-6) and start == 0.0
    assert curve[-1] < 0.15  # it cools, logarithmically slowly


def test_growth_fit_finds_the_onset_and_the_exponent():
    """n_cl = A (t - t*)^-2 with t* = 0.9 t0, 2 % noise: xi and t* come back within their
    interval; a fit with t* = 0 (the former method) would report a slope of 4.9."""
    from wetmd.analysis.growth import fit_growth

    t0 = 100.0
    t = np.linspace(100, 300, 12)
    n = 5e6 * (t - 90.0) ** -2.0 * np.exp(np.random.default_rng(1).normal(0, 0.02, len(t)))
    fit = fit_growth(t, n, t0)
    assert fit.xi == pytest.approx(2.0, abs=0.02) and fit.t_star == pytest.approx(90.0, abs=0.5)
    assert fit.xi_interval[0] < 2.0 < fit.xi_interval[1] and fit.xi_interval[1] - fit.xi_interval[0] < 0.1
    assert fit.window == (100.0, 300.0) and fit.points == 12
    assert -np.polyfit(np.log(t), np.log(n), 1)[0] == pytest.approx(4.9, abs=0.1)


def test_growth_with_the_papers_onset_t_star_equal_to_t0():
    """The paper's method sets t* = t0. On n_cl = A (t - t0)^-2 it recovers xi = 2 exactly
    (over the snapshots after t0); on data whose onset is really 0.8 t0 it reports the
    slope of log n against log(t - t0), which is not 2 (here 1.49 over t0..3t0), where the
    free fit finds 2 again: the two methods answer different questions."""
    from wetmd.analysis.growth import fit_growth, fit_growth_from

    t0 = 100.0
    t = np.linspace(100, 300, 12)
    exact = fit_growth_from(t, 5e6 * np.where(t > t0, t - t0, 1.0) ** -2.0, t0, t_star=t0)
    assert exact.xi == pytest.approx(2.0, abs=1e-12) and exact.t_star == t0
    assert exact.window == (t[1], 300.0) and exact.points == 11  # t = t0 itself left out: log 0
    # the snapshot a run schedules at t0 lands there to rounding: left out too, not a log(t - t0) of -14
    rounded = t.copy()
    rounded[0] = t0 * (1 + 6e-7)
    counts = 5e6 * np.where(t > t0, t - t0, 1.0) ** -2.0
    assert fit_growth_from(rounded, counts, t0, t_star=t0).xi == pytest.approx(2.0, abs=1e-12)
    early = 5e6 * (t - 80.0) ** -2.0
    onset_t0 = fit_growth_from(t, early, t0, t_star=t0)
    assert onset_t0.xi == pytest.approx(-np.polyfit(np.log(t[1:] - t0), np.log(early[1:]), 1)[0], rel=1e-12)
    assert onset_t0.xi == pytest.approx(1.49, abs=0.01)
    assert fit_growth(t, early, t0).xi == pytest.approx(2.0, abs=1e-3)


def test_growth_fit_window_leaves_out_early_and_finite_size_snapshots():
    from wetmd.analysis.growth import fit_growth

    t0 = 100.0
    t = np.linspace(40, 400, 19)
    n = 5e6 * np.clip(t - 90.0, 5.0, None) ** -2.0
    largest = np.where(t > 300, 0.8, 0.1)  # percolated after t = 300
    fit = fit_growth(t, n, t0, largest)
    assert fit.window == (100.0, 300.0) and fit.xi == pytest.approx(2.0, abs=1e-6)
    assert np.isnan(fit_growth(t[:7], n[:7], t0).xi)  # four snapshots after t0: too few


def test_collapse_quality_tells_a_scaling_family_from_one_that_changes_shape():
    """N_m = N m_bar^-2 exp(-m / m_bar) (the scaling form N_m = m^-2 f(m / m_bar)) for
    m_bar = 4..32 collapses: its scatter is a small fraction of the unscaled one, also as
    Poisson counts (most masses then hold no cluster or one: the log bins of m, read
    per unit mass, take that). A family of power laws whose exponent changes with time
    does not collapse (ratio 1.6); three snapshots are the least the measure takes."""
    from wetmd.analysis.growth import collapse_quality

    n = 100000
    m = np.arange(n + 1, dtype=float)

    def mean_mass(d):
        return float((m**2 * d).sum() / (m * d).sum())

    scaling = [np.where(m > 0, n / mbar**2 * np.exp(-m / mbar), 0.0) for mbar in (4.0, 8.0, 16.0, 32.0)]
    assert collapse_quality(scaling, [mean_mass(d) for d in scaling], n) < 0.1
    counts = [np.random.default_rng(1).poisson(d) for d in scaling]
    assert collapse_quality(counts, [mean_mass(d) for d in counts], n) < 0.1
    shapes = [np.where(m > 0, n * np.maximum(m, 1.0) ** -tau, 0.0) for tau in (1.5, 2.0, 2.5, 3.0)]
    assert collapse_quality(shapes, [mean_mass(d) for d in shapes], n) > 1.0  # fails the study's 0.5
    assert np.isnan(collapse_quality(scaling[:2], [mean_mass(d) for d in scaling[:2]], n))


def test_gamma_interval_covers_the_true_gamma_of_noisy_correlated_curves():
    """The late law with gamma = 0.02 and correlated noise on T (AR(1), rho = 0.9, as
    successive samples of one run are): over 40 realisations the 95 % interval covers
    the true gamma in at least 85 % of them; with little noise it is narrow."""
    from wetmd.analysis.cooling import gamma_interval

    t = np.linspace(0, 5000, 200)
    clean = late_law(t, gamma=0.02, t_start=0.0, t_start_temperature=0.25, rupture_energy=1.0)
    rng = np.random.default_rng(7)
    covered, widths = 0, []
    for _ in range(40):
        noise = np.zeros(len(t))
        for k in range(1, len(t)):
            noise[k] = 0.9 * noise[k - 1] + rng.normal(0, 0.002)
        low, high = gamma_interval(t, clean * (1 + noise), 1.0, below=0.3)
        covered += low < 0.02 < high
        widths.append(high - low)
    assert covered >= 34
    assert 0 < np.median(widths) < 0.3 * 0.02  # an interval, not a shrug
    low, high = gamma_interval(t, clean * (1 + 1e-5 * rng.normal(size=len(t))), 1.0, below=0.3)
    assert low < 0.02 < high and high - low < 0.01 * 0.02  # little noise, a narrow interval


def test_growth_octaves_give_the_local_exponent_with_t_star_equal_to_t0():
    """n_cl = A (t - t0)^-2 gives xi = 2 in every octave of t - t0 (0.05-0.1 t0, 0.1-0.2, ...);
    an onset at 0.8 t0 gives a local slope that grows towards 2 with t - t0 (2 (t - t0) / (t - 0.8 t0)
    within each octave): the window a fit with t* = t0 needs to find 2."""
    from wetmd.analysis.growth import growth_octaves

    t0 = 100.0
    t = t0 + 5.0 * np.arange(0, 61)  # every 0.05 t0 to 4 t0
    exact = growth_octaves(t, 5e6 * np.where(t > t0, t - t0, 1.0) ** -2.0, t0, t0)
    # 0.05-0.1 t0 holds one snapshot (left out); then 0.1-0.2, 0.2-0.4, 0.4-0.8, 0.8-1.6, 1.6-3.2 t0
    assert [w[:2] for w in exact] == [[110.0, 115.0], [120.0, 135.0], [140.0, 175.0], [180.0, 255.0], [260.0, 400.0]]
    assert [w[2] for w in exact] == pytest.approx([2.0] * len(exact), abs=1e-9)
    early = growth_octaves(t, 5e6 * (t - 80.0) ** -2.0, t0, t0)
    slopes = [w[2] for w in early]
    assert slopes == pytest.approx([0.76, 1.14, 1.46, 1.70, 1.83], abs=0.01)


def test_the_scaling_regime_fit_reads_the_slope_from_2_t0_to_the_percolation_time():
    """On n_cl = A (t - 0.8 t0)^-2 with t* = t0 the slope steepens with t: from t0 on the fit
    reads about 1.52 (the onset's shallow octaves weigh in); over 2 t0 to the percolation time
    (3.5 t0 here) it reads the scaling regime's 1.77, the exact slope of that window; the
    snapshots at and after percolation are left out, and fewer than five is not fitted."""
    from wetmd.analysis.growth import fit_growth_from, fit_growth_scaling

    t0 = 100.0
    t = t0 + 5.0 * np.arange(0, 81)  # every 0.05 t0 to 5 t0
    counts = 5e6 * (t - 80.0) ** -2.0
    whole = fit_growth_from(t, counts, t0, t0)
    scaling = fit_growth_scaling(t, counts, t0, end=350.0)
    inside = (t >= 200.0) & (t < 350.0)
    expected = -np.polyfit(np.log(t[inside] - t0), np.log(counts[inside]), 1)[0]
    assert scaling.xi == pytest.approx(expected, rel=1e-12) and scaling.xi == pytest.approx(1.77, abs=0.01)
    assert scaling.window == (200.0, 345.0) and scaling.points == inside.sum()
    assert whole.xi < scaling.xi - 0.2
    assert math.isnan(fit_growth_scaling(t, counts, t0, end=215.0).xi)  # 200, 205, 210: three snapshots
    assert fit_growth_scaling(t, counts, t0, end=None).window == (200.0, 500.0)  # no percolation: to the end


def test_the_fit_objects_read_back_laws_made_exactly():
    """CoolingFit on T0 (1 - t/t0)^2 gives t0 to rounding and no late law above 0.3 dE;
    GrowthFits on n = A (t - t0)^-2 gives xi = 2 with t* = t0, over every snapshot after
    t0 and over the scaling regime from 2 t0 on."""
    from wetmd.analysis.cooling import CoolingFit
    from wetmd.analysis.growth import GrowthFits

    t0, t_init = 150.0, 45.0
    time = np.linspace(0.0, 0.9 * t0, 40)
    cooling = CoolingFit(t_init, 1.0, t0).compute(time, t_init * (1 - time / t0) ** 2)
    assert cooling.t0 == pytest.approx(t0, rel=1e-12) and cooling.early_samples == 21  # 0 < 3.46 k <= 75
    assert cooling.gamma is None and cooling.late_samples == 0 and cooling.gamma_interval == (None, None)
    dry = CoolingFit(t_init, 0.0, None).compute(time, np.full(40, t_init))
    assert dry.t0 is None and dry.early_samples is None and dry.late_samples == 0
    times = t0 * np.linspace(1.0, 4.0, 31)
    counts = 1e6 * np.maximum(times - t0, 1e-9) ** -2.0
    growth = GrowthFits(t0).compute(times, counts, np.zeros(31), None)
    assert growth.onset.xi == pytest.approx(2.0, rel=1e-9) and growth.onset.points == 30  # t0 itself left out
    assert growth.scaling.xi == pytest.approx(2.0, rel=1e-9) and growth.scaling.window[0] >= 2 * t0
    assert [xi for _, _, xi in growth.octaves] == pytest.approx([2.0] * len(growth.octaves), rel=1e-9)
