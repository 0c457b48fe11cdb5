"""The run loop's guards: when a run stops as untrustworthy. A guard decides whether a run
stops, never its trajectory, so it lives apart from the engines' physical models; each
engine says what to change when one trips (its ``guard_advice``).

The MD's guards are scene keys (`GUARD_KEYS` of ``md``); the event-driven engine is exact
to rounding and has fixed ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import SimulationError
from .units import DIAMETER

GUARD_KEYS = ("energy_tolerance", "drift_tolerance", "max_overlap")
"""The md keys that decide only whether a run stops with an error, never its trajectory."""
EVENT_DRIVEN_ENERGY_TOLERANCE = 1e-9
"""The event-driven engine's relative tolerance on E_kin + E_diss = E_kin(0): rounding only."""
EVENT_DRIVEN_DRIFT_TOLERANCE = 1e-6
"""Its tolerance on the balance's change over the drift window: rounding only."""


@dataclass(frozen=True)
class Guards:
    """The checks of every sample (`wetmd.simulation.run`).

    energy_tolerance: the largest |E_kin + E_pot + E_diss - E_0| / E_0.
    drift_tolerance: the largest change of that balance over the drift window, over the
        window's mean kinetic energy.
    max_overlap: the deepest core overlap [d] in a sample interval (inf: hard spheres).
    """

    energy_tolerance: float
    drift_tolerance: float
    max_overlap: float

    @classmethod
    def of(cls, scene, engine: str) -> "Guards":
        """The guards of a run of `engine` ('md' or 'ed') with `scene`."""
        if engine == "md":
            return cls(**{key: scene["md"][key] for key in GUARD_KEYS})
        return cls(EVENT_DRIVEN_ENERGY_TOLERANCE, EVENT_DRIVEN_DRIFT_TOLERANCE, math.inf)

    def check(self, obs: dict, engine, drift_window: str) -> None:
        """Raise `SimulationError` with the engine's advice where a sample's observables
        `obs` break a guard (or a value is not finite); `drift_window` names the window."""
        where = f"at t = {engine.time:.6g}"
        advice = engine.guard_advice
        bad = [k for k, v in obs.items() if not math.isfinite(v)]
        if bad:
            raise SimulationError(f"non-finite {', '.join(bad)} {where}: {advice}")
        if abs(obs["energy_error"]) > self.energy_tolerance:
            raise SimulationError(
                f"energy balance broken {where}: relative error {obs['energy_error']:.3g} "
                f"exceeds the tolerance {self.energy_tolerance:.3g}; {advice}"
            )
        if abs(obs["energy_drift"]) > self.drift_tolerance:
            raise SimulationError(
                f"energy drift {where}: the balance changed by {obs['energy_drift']:.3g} times the "
                f"mean kinetic energy over the last {drift_window}, more than the tolerance "
                f"{self.drift_tolerance:.3g}; {advice}"
            )
        worst = obs.get("max_overlap", 0.0)
        if worst > self.max_overlap * DIAMETER:
            raise SimulationError(
                f"cores overlap by {worst:.3g} d {where}, or in the sample interval before it, more than "
                f"md.max_overlap = {self.max_overlap}: the time step {obs.get('time_step', math.nan):.3g} is too "
                f"large or the core too soft; {advice}"
            )
