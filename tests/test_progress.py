"""The progress bar's rate and time left: from the recent rate, in one fixed unit."""

import pytest

from wetmd.progress import ProgressBar, RecentRate


def test_rate_is_the_recent_one_when_a_run_slows_down():
    rate = RecentRate(window=10.0, fraction=0.0)
    for second in range(100):  # 1 unit/s for 100 s, then 0.1 unit/s
        rate.add(float(second), float(second))
    for second in range(100, 200):
        rate.add(float(second), 99.0 + 0.1 * (second - 99))
    assert rate.rate == pytest.approx(0.1)  # the mean since the start would say 0.55
    assert rate.remaining(total=200.0) == pytest.approx((200.0 - rate.points[-1][1]) / 0.1)


def test_window_grows_with_the_age_of_the_run():
    rate = RecentRate(window=10.0, fraction=0.5)
    for second in range(101):
        rate.add(float(second), 2.0 * second)
    span = rate.points[-1][0] - rate.points[0][0]
    assert 50.0 <= span <= 51.0 and rate.rate == pytest.approx(2.0)


def test_no_estimate_before_two_points_or_without_progress():
    rate = RecentRate()
    assert rate.rate is None and rate.remaining(1.0) is None
    rate.add(0.0, 0.0)
    rate.add(1.0, 0.0)
    assert rate.rate == 0.0 and rate.remaining(1.0) is None


def test_bar_shows_simulated_time_per_second_never_inverted(capsys):
    bar = ProgressBar(total=10.0, initial=0.0, enabled=True)
    for t in (0.001, 0.002):  # a slow run: far below one unit per second
        bar.update(t, "T/T0=1")
    text = bar.bar.format_meter(**bar.bar.format_dict)
    bar.close()
    assert "tau/s" in text and "s/tau" not in text and "T/T0=1" in text
