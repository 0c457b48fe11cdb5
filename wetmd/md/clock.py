"""The MD engine's clock and ledger (`MDClock`), saved and restored whole."""

from __future__ import annotations

from dataclasses import dataclass

from ..records import from_flat


@dataclass
class MDClock:
    """The MD engine's clock and ledger; its fields are the checkpoint's scalars.

    `t_start` [time] is the time at step `steps_base` (the last change of dt),
    `steps_taken` the engine's own steps, `step_offset` those of the state it began from;
    `level` the adaptive core's level, `rebuilds` the neighbour-list rebuilds; `ruptures`
    and `dissipated_before` [dE] what the device counters add to; `wall_time` [s] spent
    advancing, resumes included.
    """

    t_start: float
    steps_taken: int
    steps_base: int
    step_offset: int
    level: int
    rebuilds: int
    ruptures: int
    dissipated_before: float
    wall_time: float

    @classmethod
    def from_saved(cls, saved: dict) -> "MDClock":
        """The clock of a checkpoint's scalars (older checkpoints lack `steps_base`, `level`)."""
        return from_flat(cls, saved, defaults={"steps_base": 0, "level": 0})

    @classmethod
    def starting_from(cls, state, level: int, rupture_energy: float) -> "MDClock":
        """A new run's clock from `state` (a `wetmd.state.State`): its time, steps and
        ruptures, the dissipation beyond dE per rupture [dE] it carries, at the core's `level`."""
        return cls(t_start=state.time, steps_taken=0, steps_base=0, step_offset=state.step, level=level, rebuilds=0,
                   ruptures=state.ruptures, dissipated_before=state.dissipated - state.ruptures * rupture_energy,
                   wall_time=0.0)

    def time(self, dt: float) -> float:
        """The time now [time] at the step `dt` [time] in force since `steps_base`."""
        return self.t_start + (self.steps_taken - self.steps_base) * dt
