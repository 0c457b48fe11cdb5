"""The handoff from the event-driven hard spheres to the soft-core MD at the same temperature.

A hard-sphere state holds no potential energy; the MD stores some in its overlapping cores
and in bridged pairs on its shell. `soft_sphere_state` scales the velocities once so that
the MD continues a state at its temperature (`wetmd run --match-temperature`). It runs the
MD, so it sits above the engines, not beside the initial states of `wetmd.initial`.
"""

from __future__ import annotations

import numpy as np

from .md import MDEngine
from .scene import Scene
from .state import State
from .units import DIAMETER, MASS

RELAXATION_CAGE_TIMES = 20
"""Length of the MD relaxation in `soft_sphere_state`, in cage times (d_c - d) / (T / m)^(1/2):
the time a bridged particle takes to cross the well it rattles in. The MD's potential
energy in a clustered gas settles within a few."""


def soft_sphere_state(state: State, scene: Scene, cage_times: float = RELAXATION_CAGE_TIMES,
                      reads: int = 20) -> tuple[State, float]:
    """A state of the event-driven hard spheres made fit for the soft-core MD at the same
    kinetic temperature: the velocities scaled once by the returned factor.

    The MD stores part of a clustered gas's energy as potential energy (overlapping cores,
    pairs in the rupture shell): about a tenth of the kinetic energy at T = 0.1 dE. Started
    from a hard-sphere state as it is, the MD takes that energy from the kinetic energy
    within a few cage times, and the thermally activated ruptures (rate ~ exp(-dE / T))
    slow down with the temperature. Here the MD relaxes a copy of `state` for `cage_times`
    cage times (at the stiffness its adaptive rule sets there); its mean potential energy
    U_1 and kinetic energy K_1 over the second half are read at `reads` times, and the
    velocities are scaled so that the energy becomes K_0 + U_1 K_0 / K_1 - U_0 (K_0, U_0: the
    state's kinetic energy and its MD potential energy; U taken proportional to T). The
    continuation then holds the state's temperature, less what it dissipates. The energy
    added is (factor^2 - 1) K_0; ``state.dissipated`` is left as it was.

    Raises:
        ValueError: when the state is at rest (T = 0), or holds more MD potential energy
            than the relaxed MD (bridged pairs inside a shell law's shell, which rupture
            on the first steps).
    """
    if not state.temperature() > 0.0:
        raise ValueError(f"soft_sphere_state: the state's temperature is {state.temperature()!r}; a state at rest "
                         "has no temperature to match")
    engine = MDEngine(scene, state.copy())
    k0 = state.kinetic_energy()
    u0 = engine.observables()["potential_energy"]
    cage = (scene.rupture_distance - DIAMETER) / np.sqrt(state.temperature() / MASS)
    start, duration = engine.time, cage_times * cage
    kinetic, potential = [], []
    for k in range(1, reads + 1):
        engine.advance_to(start + duration * (0.5 + 0.5 * k / reads))
        obs = engine.observables()
        kinetic.append(obs["kinetic_energy"])
        potential.append(obs["potential_energy"])
    target = k0 + float(np.mean(potential)) * k0 / float(np.mean(kinetic)) - u0
    if target <= 0.0:
        raise ValueError(f"soft_sphere_state: the state holds E_pot = {u0:.4g} in the MD, more than the "
                         f"relaxed MD stores ({np.mean(potential):.4g}) plus E_kin = {k0:.4g}: it is no "
                         "hard-sphere state of this MD model (a shell law's shell inside d_c?)")
    factor = float(np.sqrt(target / k0))
    out = state.copy()
    out.velocities = out.velocities * factor
    return out, factor
