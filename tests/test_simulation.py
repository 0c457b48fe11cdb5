"""The run loop's energy checks: against E_0, and the drift against the window's mean kinetic energy."""

import math

import numpy as np
import pytest

from wetmd.ed import EventDrivenEngine
from wetmd.errors import SimulationError
from wetmd.guards import Guards
from wetmd.initial import initial_state
from wetmd.io.h5md import H5MDWriter, RunFile
from wetmd.scene import Scene
from wetmd.simulation import DRIFT_WINDOW, run

LATE = {"system": {"n_particles": 200, "temperature": 0.2}, "run": {"t_end": 1.0, "sample_interval": 0.05}}


def late_gas(heating: float, tmp_path):
    """A cold gas that has already dissipated 1000 times its kinetic energy (as after
    t0), run with the event-driven engine; from t = 0.5 t0 on the observables report
    `heating` times the kinetic energy more, as if the clusters heated up by that much."""
    scene = Scene.from_dict(LATE)
    state = initial_state(scene)
    state.dissipated = 1000.0 * state.kinetic_energy()
    engine = EventDrivenEngine(scene, state)
    honest = engine.observables
    extra = heating * state.kinetic_energy()

    def observables():
        values = honest()
        if engine.time > 0.5 * scene.t0:
            values["kinetic_energy"] += extra
        return values

    engine.observables = observables
    path = tmp_path / "late.h5md"
    with H5MDWriter(path, scene, "ed") as writer:
        run(engine, scene, writer, progress=False, guards=Guards(0.02, 0.05, math.inf))  # the MD's defaults
    return scene, path, extra


def test_heating_of_a_cold_gas_is_caught_by_the_drift_not_by_the_balance(tmp_path):
    """10 % of the kinetic energy appearing from nowhere is 1e-4 of E_0: far inside the
    2 % balance check, about 0.1 / (1 + 0.1 / 6) of the window's mean kinetic energy (six
    samples, the last one heated) for the drift check."""
    with pytest.raises(SimulationError, match=r"energy drift at t = .*: the balance changed by 0\.09\d* times the "
                                              r"mean kinetic energy over the last 0\.25 t0"):
        late_gas(0.10, tmp_path)
    with RunFile(tmp_path / "late.h5md") as result:
        status = result.metadata["status"]
        # the event-driven engine's own advice: no md key mends an exact engine
        assert "no key of the scene mends this" in status and "md.dt" not in status
        time, error = result.observable("energy_error")
        _, drift = result.observable("energy_drift")
        _, kinetic = result.observable("kinetic_energy")
    assert np.max(np.abs(error)) < 2e-4  # the balance against E_0 never noticed
    assert np.all(np.abs(drift[time <= 0.5 * Scene.from_dict(LATE).t0]) < 1e-9)  # exact before the heating
    assert drift[-1] == pytest.approx(0.1 * kinetic[0] / window_mean(time, kinetic, len(time) - 1), rel=1e-6)


def window_mean(time, kinetic, k):
    """The mean kinetic energy of the drift window of sample k: from the latest sample at or
    before t_k - DRIFT_WINDOW t0 to sample k, by hand."""
    window = DRIFT_WINDOW * Scene.from_dict(LATE).t0
    start = max(i for i in range(k + 1) if i == 0 or time[i] <= time[k] - window)
    return np.mean(kinetic[start:k + 1])


def test_a_bound_pair_turning_does_not_trip_the_drift():
    """The same balance error (1e-3 dE) against a pair's kinetic energy: now 1e-4 dE as it
    turns, 1 dE on average over the window: the drift is 1e-3, not 10."""
    from wetmd.simulation import drift_of

    history = [(0.0, 5.0, 1.0), (0.1, 5.0, 1.9), (0.2, 5.0, 0.1), (0.3, 5.001, 1e-4)]
    assert drift_of(history) == pytest.approx(0.001 / np.mean([1.0, 1.9, 0.1, 1e-4]))


def test_drift_is_measured_over_the_window_only(tmp_path):
    """A jump of 4 % of the kinetic energy (under the 5 % tolerance) is in the drift for
    0.25 t0 after it, and then leaves the window: the drift returns to zero, while the
    balance against E_0 keeps it."""
    scene, path, extra = late_gas(0.04, tmp_path)
    with RunFile(path) as result:
        time, drift = result.observable("energy_drift")
        _, error = result.observable("energy_error")
        _, kinetic = result.observable("kinetic_energy")
    t = time / scene.t0
    jumped = (t > 0.5 + 1e-9) & (t <= 0.5 + DRIFT_WINDOW + 1e-9)  # 0.55 ... 0.75: the reference is t = 0.5
    means = [window_mean(time, kinetic, k) for k in np.flatnonzero(jumped)]
    assert jumped.sum() == 5 and np.allclose(drift[jumped], extra / np.array(means), rtol=1e-6)
    assert np.all(np.abs(drift[t > 0.5 + DRIFT_WINDOW + 1e-9]) < 1e-9)
    assert error[-1] == pytest.approx(error[jumped][0], rel=1e-6) == pytest.approx(extra / (1001 * kinetic[0]))
