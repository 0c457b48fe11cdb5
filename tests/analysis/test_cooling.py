"""Cooling-law fits recover the parameters of synthetic curves."""

import numpy as np
import pytest
from scipy.integrate import quad

from wetmd.analysis.cooling import early_law, fit_gamma, fit_t0, late_law, late_law_integral, late_primitive


def test_fit_t0_recovers_t0(rng):
    t = np.linspace(0, 100, 60)
    temperature = early_law(t, 45.0, 130.0) * (1 + 0.003 * rng.normal(size=t.size))
    assert fit_t0(t, temperature, 45.0, t_max=65.0) == pytest.approx(130.0, rel=5e-3)


def test_late_primitive_is_an_antiderivative_of_exp_one_over_x():
    exact = quad(lambda x: np.exp(1 / x), 0.1, 0.3)[0]
    assert late_primitive(0.3) - late_primitive(0.1) == pytest.approx(exact, rel=1e-10)


def test_fit_gamma_recovers_gamma():
    t = np.linspace(0, 5000, 80)
    curve = late_law(t, gamma=0.02, t_start=0.0, t_start_temperature=0.25, rupture_energy=1.0)
    # on the law, the integral is linear in time
    np.testing.assert_allclose(late_law_integral(curve, 0.25, 1.0), 0.02 * t, rtol=1e-6, atol=1e-9)
    gamma, start = fit_gamma(t, curve, 1.0, below=0.3)
    assert gamma == pytest.approx(0.02, rel=1e-6) and start == 0.0
    assert curve[-1] < 0.15  # it cools, logarithmically slowly


def test_growth_exponent_of_a_power_law():
    from wetmd.analysis.run import growth_exponent

    t = np.linspace(100, 250, 8)
    assert growth_exponent(t, 3.0 * t**2, t0=100.0) == pytest.approx(2.0, rel=1e-12)
    assert np.isnan(growth_exponent(t[:2], t[:2], t0=100.0))


def test_growth_exponent_ignores_saturated_sizes():
    from wetmd.analysis.run import growth_exponent

    t = np.linspace(100, 250, 8)
    mass = np.minimum(t**2 / 1e3, 40.0)  # saturates at 40 of 400 particles
    assert growth_exponent(t, t**2 / 1e3, t0=100.0, n_particles=10**6) == pytest.approx(2.0, rel=1e-12)
    assert np.isnan(growth_exponent(t, mass, t0=100.0, n_particles=400))
