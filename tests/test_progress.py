"""The progress bar's rate and time left: from the recent rate, in one fixed unit."""

import io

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


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_bar_shows_simulated_time_per_second_never_inverted():
    bar = ProgressBar(total=10.0, initial=0.0, enabled=True, stream=Terminal())
    for t in (0.001, 0.002):  # a slow run: far below one unit per second
        bar.update(t, "T/T0=1")
    text = bar.bar.format_meter(**bar.bar.format_dict)
    bar.close()
    assert "tau/s" in text and "s/tau" not in text and "T/T0=1" in text


def test_a_log_file_gets_plain_lines_not_carriage_returns():
    log = io.StringIO()  # not a terminal: a batch job's stderr
    clock = iter([0.0, 1.0, 40.0, 41.0, 90.0])
    bar = ProgressBar(total=10.0, initial=0.0, enabled=True, stream=log, clock=lambda: next(clock))  # t = 0 s
    bar.update(1.0, "T/T0=0.9")  # 1 s: too soon for a line
    bar.update(5.0, "T/T0=0.5")  # 40 s: a line
    bar.update(6.0)  # 41 s: too soon
    bar.update(10.0)  # the end: always a line
    bar.close()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 2
    assert lines[0].startswith("wetmd: t = 5 of 10 tau (50 %)") and "T/T0=0.5" in lines[0]
    assert lines[1].startswith("wetmd: t = 10 of 10 tau (100 %)") and "tau/s" in lines[1]


def test_the_last_line_is_written_when_a_run_stops_between_two_lines():
    log = io.StringIO()
    clock = iter([0.0, 5.0])
    bar = ProgressBar(total=10.0, initial=0.0, enabled=True, stream=log, clock=lambda: next(clock))
    bar.update(9.99)  # 5 s in, short of the end by rounding: no line yet
    assert log.getvalue() == ""
    bar.close()
    assert log.getvalue().startswith("wetmd: t = 9.99 of 10 tau (100 %)")


@pytest.mark.parametrize("stream", [Terminal, io.StringIO])
def test_a_run_that_ends_half_a_step_short_shows_a_full_bar(stream):
    """The MD's last step lands within half a step of t_end; the run's last update says
    `final`, and the bar (or the last plain line) reads 100 %, not 99.9 %."""
    out = stream()
    bar = ProgressBar(total=14.5106, initial=0.0, enabled=True, stream=out)
    bar.update(7.0)
    bar.update(14.5105, final=True)
    bar.close()
    text = out.getvalue()
    assert ("100%|##########|" in text) if stream is Terminal else ("(100 %)" in text and "t = 14.51 of" in text)
    assert "#9|" not in text
