"""Paired verdicts (`wetmd.paired`): Student-t intervals on seeds, and criteria that can say "differ"."""

import math

import numpy as np
import pytest
from scipy import stats

from wetmd import paired


def test_the_interval_is_students_t_on_seeds_minus_one_degrees_of_freedom():
    d = np.array([0.01, 0.03, 0.02])
    mean, low, high = paired.interval(d)
    half = 4.302652729911275 * 0.01 / math.sqrt(3)  # t_{0.975, 2} = 4.3027, s = 0.01
    assert mean == pytest.approx(0.02) and (low, high) == (pytest.approx(0.02 - half), pytest.approx(0.02 + half))
    assert paired.t_factor(6) == pytest.approx(stats.t.ppf(0.975, 5)) == pytest.approx(2.5706, abs=1e-4)
    assert math.isnan(paired.interval([0.1])[1])


@pytest.mark.parametrize("differences, ok", [
    ([0.040, 0.041, 0.039], False),  # 4 % off, tightly: the interval [3.75, 4.25] % lies beyond 3 %
    ([0.028, 0.029, 0.030], True),  # within the tolerance
    ([0.02, 0.06, 0.04], True),  # 4 % on average, but the interval [-1, 9] % reaches within 3 %
    ([-0.040, -0.041, -0.039], False),  # beyond on the other side
])
def test_a_criterion_differs_only_when_its_interval_lies_wholly_beyond_the_tolerance(differences, ok):
    check = paired.check("T", differences, 0.03)
    assert check.ok is ok
    assert (check.beyond > 0) is (not ok)


def test_a_time_series_is_judged_by_its_mean_and_its_largest_excursion_each_against_its_own_noise():
    """Three seeds, 50 samples: a common seed scatter of 5 % cancels in the pairs. An offset
    of +1 % everywhere agrees; a bump of +8 % over a few samples leaves the mean within 3 %
    but its excursion beyond 6 % (where it lies is reported); a +4 % offset differs in the mean."""
    rng = np.random.default_rng(7)
    times = np.linspace(0, 1, 50)
    noise = rng.normal(0, 0.002, (3, 50))  # the engines' own paired noise
    cases = {"offset 1 %": 0.01 + noise, "offset 4 %": 0.04 + noise,
             "bump": np.where((times > 0.6) & (times < 0.7), 0.08, 0.0) + noise}
    reference = (1 - times / 1.2) ** 2  # a cooling curve: the early samples weigh most in the mean
    results = {name: paired.series_checks("T", reference * (1 + d), reference * np.ones((3, 1)), times, 0.03, 0.06)
               for name, d in cases.items()}
    assert [c.ok for c in results["offset 1 %"]] == [True, True]
    assert [c.ok for c in results["offset 4 %"]] == [False, True]
    mean, peak = results["bump"]
    assert mean.ok and not peak.ok and 0.6 < peak.where < 0.7
    assert paired.verdict(results["bump"])[0] == "differ" and "largest excursion" in paired.verdict(results["bump"])[1]
    assert paired.verdict(results["offset 1 %"])[0] == "agree"
    one_seed = paired.series_checks("T", 1 + cases["offset 4 %"][:1], np.ones((1, 50)), times, 0.03, 0.06)
    assert paired.verdict(one_seed)[0] is None and "one seed" in paired.verdict(one_seed)[1]


def test_pairing_sees_an_offset_that_the_seed_scatter_would_hide():
    """T_ed scattering by 5 % from seed to seed hides a 4 % MD offset against the spread of the
    seed means; the paired differences, from the same initial states, show it."""
    rng = np.random.default_rng(3)
    gas = 1.0 + rng.normal(0, 0.05, (3, 1)) + rng.normal(0, 0.01, (3, 40))  # each seed's own gas, warmer or cooler
    t_ed = gas * (1 + rng.normal(0, 0.002, gas.shape))
    t_md = 1.04 * gas * (1 + rng.normal(0, 0.002, gas.shape))
    assert not paired.check("T", (t_md / t_ed - 1).mean(axis=1), 0.03).ok
    unpaired = t_md.mean(axis=1) - t_ed.mean(axis=1)[::-1]  # seeds matched at random: no pairing
    assert paired.check("T", unpaired, 0.03).ok


def test_the_window_mean_weighs_the_hot_samples_where_the_pairs_noise_is_least():
    """Late samples of a cooling run, at a few per cent of T0, scatter by +-8 % from pair to
    pair; a mean of per-sample ratios takes that in full, the deviation of the time-mean
    hardly: its interval stays narrow, and a 4 % offset throughout still differs."""
    rng = np.random.default_rng(11)
    times = np.linspace(0, 1, 101)
    reference = np.tile(45 * (1 - times / 1.01) ** 2, (3, 1))
    scatter = 0.002 + 0.08 * times**4  # the relative noise grows as the gas cools
    md = reference * (1 + rng.normal(0, 1, reference.shape) * scatter)
    mean, _ = paired.series_checks("T", md, reference, times, 0.03, 0.06)
    ratios = paired.check("T", (md / reference - 1).mean(axis=1), 0.03)
    assert mean.high - mean.low < (ratios.high - ratios.low) / 3 and mean.high - mean.low < 0.01
    warm, _ = paired.series_checks("T", 1.04 * md, reference, times, 0.03, 0.06)
    assert warm.ok is False
