"""Free-flight root finding: exact roots, stable forms, and pairs at the boundary."""

import math

import pytest

from wetmd.ed.flight import INF, time_to_reach_inward, time_to_reach_outward


def coefficients(r, v, sigma):
    """b, a, c for a 1-D relative position r and velocity v."""
    return r * v, v * v, r * r - sigma * sigma


def test_inward_root():
    assert time_to_reach_inward(*coefficients(3.0, -2.0, 1.0)) == pytest.approx(1.0)
    assert time_to_reach_inward(*coefficients(3.0, 2.0, 1.0)) == INF  # receding


def test_inward_miss_and_graze():
    # 3-D: offset 1.5 sideways, never reaches 1.0
    b, a, c = (3.0 * -1.0), 1.0, 3.0**2 + 1.5**2 - 1.0
    assert time_to_reach_inward(b, a, c) == INF


def test_pair_at_contact_still_approaching_is_not_missed():
    # rounding put the pair a hair inside the radius: collide now
    assert time_to_reach_inward(*coefficients(1.0 - 1e-15, -1.0, 1.0)) == 0.0
    assert time_to_reach_inward(*coefficients(1.0, -1.0, 1.0)) == 0.0


def test_outward_roots():
    assert time_to_reach_outward(*coefficients(1.0, 0.5, 1.07)) == pytest.approx(0.14)
    # moving inwards first: across the well and back to d_c (ignoring the core)
    assert time_to_reach_outward(*coefficients(1.07, -1.0, 1.07)) == pytest.approx(2 * 1.07)
    assert time_to_reach_outward(0.0, 0.0, -0.1) == INF  # at rest


def test_pair_just_past_dc_separating_is_not_missed():
    assert time_to_reach_outward(*coefficients(1.07 + 1e-15, 1.0, 1.07)) == 0.0


def test_stable_form_for_tiny_times():
    # c ~ 1e-12 inside: the textbook formula loses all digits, the stable one keeps them
    r = 1.07 - 1e-12
    t = time_to_reach_outward(*coefficients(r, 3.0, 1.07))
    assert t == pytest.approx(1e-12 / 3.0, rel=1e-3)
    assert math.isfinite(t) and t > 0
