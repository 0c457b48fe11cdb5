"""The progress bar of long runs: simulated time, its recent rate, and the time left.

The rate is always simulated time per wall-clock second (``tau/s``, tau = d (m/dE)^(1/2)),
never inverted, and the estimate of the time left uses the rate over the recent past
(`RecentRate`), not the mean since the start: the event-driven engine slows several
fold as clusters form, and the mean rate made its ETA about three times too short.

On a terminal the progress is a tqdm bar; where stderr is a file or a pipe (a batch
job's log) it is a plain line every `LINE_INTERVAL` seconds, without carriage returns.
"""

from __future__ import annotations

import sys
import time as wallclock
from collections import deque

LINE_INTERVAL = 30.0
"""Wall-clock seconds between the plain progress lines written where stderr is not a terminal."""


class RecentRate:
    """Rate of progress over the last `window` seconds of wall time (at least the last two points).

    `add(wall, done)` records that `done` units were reached at wall time `wall` [s];
    `rate` is units per second over the window; `remaining(total)` the seconds left.
    """

    def __init__(self, window: float = 30.0, fraction: float = 0.2):
        self.window = window
        self.fraction = fraction
        self.points: deque[tuple[float, float]] = deque()
        self.start: float | None = None

    def add(self, wall: float, done: float) -> None:
        if self.start is None:
            self.start = wall
        self.points.append((wall, done))
        span = max(self.window, self.fraction * (wall - self.start))  # long runs: a fifth of their age
        while len(self.points) > 2 and wall - self.points[1][0] >= span:
            self.points.popleft()

    @property
    def rate(self) -> float | None:
        if len(self.points) < 2:
            return None
        (w0, d0), (w1, d1) = self.points[0], self.points[-1]
        return (d1 - d0) / (w1 - w0) if w1 > w0 else None

    def remaining(self, total: float) -> float | None:
        rate = self.rate
        if not rate or rate <= 0:
            return None
        return max(0.0, total - self.points[-1][1]) / rate


def _clock(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60:02d}:{rest % 60:02d}"


class ProgressBar:
    """Progress over simulated time [tau] with `RecentRate`'s rate and time left: a tqdm bar
    on a terminal, plain lines elsewhere (`stream`, stderr by default, not a tty); a no-op
    when disabled. `clock` gives wall-clock seconds."""

    def __init__(self, total: float, initial: float, enabled: bool, stream=None, clock=wallclock.perf_counter):
        from tqdm import tqdm

        self.total = total
        self.clock = clock
        self.recent = RecentRate()
        self.stream = sys.stderr if stream is None else stream
        self.lines = enabled and not self.stream.isatty()
        self.last_line = clock()
        self.pending = ""
        self.bar = None if self.lines else tqdm(
            total=total, initial=min(initial, total), disable=not enabled, dynamic_ncols=True, file=self.stream,
            bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} tau [{elapsed}{postfix}]")
        self.recent.add(self.last_line, initial)

    def update(self, time: float, note: str = "", final: bool = False) -> None:
        """Move to simulated time `time` [tau]; `note` (e.g. T/T0) is shown after the rate.
        `final`: the run has reached its end (the MD's last step lands within half a step
        of it), so the bar shows it full."""
        time = self.total if final else time
        now = self.clock()
        self.recent.add(now, time)
        rate = self.recent.rate
        shown = f"{rate:.3g} tau/s" if rate is not None else "? tau/s"
        left = _clock(self.recent.remaining(self.total))
        if self.bar is not None:
            self.bar.set_postfix_str(f"<{left}, {shown}" + (f", {note}" if note else ""), refresh=False)
            self.bar.update(min(time, self.total) - self.bar.n)
        else:
            self.pending = (f"wetmd: t = {time:.4g} of {self.total:.4g} tau ({100 * time / self.total:.0f} %), "
                            f"{shown}, {left} left" + (f", {note}" if note else ""))
            if now - self.last_line >= LINE_INTERVAL or time >= self.total:
                self.last_line = now
                self._write_pending()

    def _write_pending(self) -> None:
        if self.pending:
            self.stream.write(self.pending + "\n")
            self.stream.flush()
            self.pending = ""

    def close(self) -> None:
        """End the bar, or write the last progress line not yet written (a run that ends,
        or stops, between two lines still reports where it got to)."""
        if self.bar is not None:
            self.bar.close()
        else:
            self._write_pending()
