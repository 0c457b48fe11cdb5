"""Numerical stress, fast cases: failures are detected and reported, never silently wrong."""

import numpy as np
import pytest
from helpers import cluster_scene, few_body_scene, md_scene, pair_state

from wetmd.cli import main
from wetmd.errors import SimulationError
from wetmd.initial import initial_state
from wetmd.io.h5md import RunFile
from wetmd.md import MDEngine
from wetmd.md.model import MDModel
from wetmd.scene import Scene


def test_impact_at_ten_times_the_thermal_speed_is_stopped():
    """The thermal relative speed at T0 = 45 is about 15; at 150 the default core overlaps
    by 0.3 d, which the run loop's guard (max_overlap = 0.2) stops."""
    from wetmd.guards import Guards

    scene = md_scene(few_body_scene())
    engine = MDEngine(scene, pair_state(scene, gap=1.5, speed=150.0))
    engine.advance_to(0.05)
    obs = {**engine.observables(), "energy_error": 0.0, "energy_drift": 0.0}
    with pytest.raises(SimulationError, match=r"cores overlap by 0\.[23]\d* d .* raise md.stiffness"):
        Guards.of(scene, "md").check(obs, engine, "0.25 t0")


@pytest.mark.parametrize("law, fraction, tolerance", [("well", 30, 1e-9), ("well", 120, 1e-9),
                                                     ("shell", 30, 0.1), ("shell", 120, 5e-3)])
def test_impact_at_three_times_the_thermal_speed(law, fraction, tolerance):
    """A bridged head-on pair at v = 45 bounces off the cores and ruptures: it loses dE. The
    well law (the default) takes it exactly at d_c whatever the step (the cores' contact
    paid its missed work); the shell law's 0.02-wide shell is crossed in 4.4e-4, two
    default steps (t_c / 30), an error of up to 0.1 dE, eight steps at t_c / 120 bring it
    under 5e-3 dE (the README's limits)."""
    scene = md_scene(few_body_scene(md={"force_law": law}), dt_fraction=fraction)
    state = pair_state(scene, gap=1.05, speed=45.0)
    engine = MDEngine(scene, state)
    assert engine.model.force_law == law
    engine.advance_to(0.05)
    lost = state.kinetic_energy() - engine.state().kinetic_energy()
    assert lost == pytest.approx(1.0, abs=tolerance) and engine.state().ruptures == 1


@pytest.mark.parametrize("fraction, tolerance, expected", [(30, 2e-4, 0), (15, 2e-4, 0), (10.5, 2e-4, 0),
                                                        (10.5, 1e-5, 3)])
def test_time_step_sweep_passes_or_fails_loudly(tmp_path, capsys, fraction, tolerance, expected):
    """Up to the largest dt the scene accepts (t_c / 10) the energy balance holds to 2e-4 at
    the defaults (measured 5.2e-5, 1.3e-5 and 6.3e-5 at t_c/30, t_c/15 and t_c/10.5 on this
    seeded gas: the swing of velocity Verlet's energy inside the contacts a sample finds,
    each contact paid its missed work when it ends; 8.7e-5, 2.6e-4 and 1.0e-3 with the
    shell law before its contacts were paid); a tolerance below that stops the run with
    exit status 3 and says why."""
    base = Scene.default()
    dt = MDModel.of(base).contact_time / fraction
    out = tmp_path / "run.h5"
    code = main(["run", "--out", str(out), "--quiet", "--set", "system.n_particles=300", "--set", "run.t_end=0.02",
                 "--set", "run.sample_interval=0.005", "--set", f"md.dt={dt}",
                 "--set", f"md.energy_tolerance={tolerance}"])
    assert code == expected
    with RunFile(out) as run:
        errors = np.abs(run.observable("energy_error")[1])
        if expected == 0:
            assert errors.max() <= tolerance and run.metadata["status"] == "complete"
        else:
            assert errors.max() > tolerance and run.metadata["status"].startswith("failed: energy balance broken")
            assert "lower md.dt" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("phi, ruptures", [(0.156, 300), (0.30, 1000)])
def test_dense_gas_keeps_its_books(phi, ruptures):
    """The paper's densest gas and the random-insertion limit beyond it: E_kin + E_pot +
    E_diss stays within 1e-3 of E_0 with the default step, many ruptures later."""
    scene = Scene.from_dict({"system": {"n_particles": 600, "volume_fraction": phi}, "md": {"max_neighbors": 64}})
    state = initial_state(scene)
    engine = MDEngine(scene, state)
    engine.advance_to(0.3)
    obs = engine.observables()
    total = obs["kinetic_energy"] + obs["potential_energy"] + obs["dissipated_energy"]
    assert abs(total / state.kinetic_energy() - 1) < 1e-3 and obs["rupture_count"] > ruptures


def test_float32_rupture_error_is_bounded_in_a_small_box():
    """float32 positions round at ~1e-6 L per step: in a box of ~13 d the rupture costs dE
    to 1e-2 (in float64 to 1e-4); README lists the limit for larger boxes."""
    scene = md_scene(few_body_scene(md={"precision": "float32"}))
    errors = []
    for speed in (3.1, 5.2, 8.3):
        state = pair_state(scene, gap=1.02, speed=speed)
        engine = MDEngine(scene, state)
        engine.advance_to(4 * MDModel.of(scene).contact_time + 0.25 / np.sqrt(speed**2 - 4))
        errors.append(state.kinetic_energy() - engine.state().kinetic_energy() - 1.0)
    assert np.abs(errors).max() < 1e-2


@pytest.mark.parametrize("law", ["well", "shell"])
@pytest.mark.parametrize("radius", [1.1, 2.1])
def test_bridged_cluster_never_ruptures_spuriously(radius, law):
    """13 and 55 particles, every nearest-neighbour pair bridged at 1.02 d (force-free part
    of both laws' wells) with 0.5 dE of kinetic energy in all: a rupture needs dE in one
    pair, so none may happen; the energy stays within 2e-3 dE while the particles rattle
    between their cores and the well's rim (the well law's reflection at d_c, the shell
    law's bump)."""
    scene, cluster = cluster_scene(radius, 1.02, 0.5, seed=3, force_law=law)
    engine = MDEngine(scene, cluster)
    e0 = cluster.kinetic_energy() + engine.observables()["potential_energy"]
    stretched = 0
    for k in range(1, 11):
        engine.advance_to(k * 0.5)
        obs = engine.observables()
        assert obs["rupture_count"] == 0 and obs["bridge_count"] >= len(cluster.bridges)
        assert abs(obs["kinetic_energy"] + obs["potential_energy"] - e0) < 2e-3 * scene.rupture_energy
        state = engine.state()
        r = np.linalg.norm(state.positions[state.bridges[:, 0]] - state.positions[state.bridges[:, 1]], axis=1)
        stretched += int(np.sum(r > scene.rupture_distance - max(MDModel.of(scene).shell_width, 0.005)))
    assert stretched > 0  # bridges reached the rim: the test exercised the well's rule or the bump


def test_broken_energy_balance_stops_the_run(tmp_path, capsys):
    """At the largest accepted step a 300-particle gas drifts by ~1e-4 per sample: with
    md.energy_tolerance = 1e-7 the run stops at once with exit status 3, says by how much,
    and leaves a readable file marked failed."""
    out = tmp_path / "run.h5"
    dt = MDModel.of(Scene.default()).contact_time / 10
    code = main(["run", "--out", str(out), "--quiet", "--set", "system.n_particles=300", "--set", "run.t_end=0.02",
                 "--set", "run.sample_interval=0.005", "--set", f"md.dt={dt}", "--set", "md.energy_tolerance=1e-7"])
    assert code == 3
    assert "energy balance broken at t = " in capsys.readouterr().err
    with RunFile(out) as run:
        assert run.metadata["status"].startswith("failed: energy balance broken")
        assert np.abs(run.observable("energy_error")[1][-1]) > 1e-7


def test_non_finite_observable_stops_the_run(tmp_path, monkeypatch):
    """A value turning NaN is caught at the next sample: the run stops, names it, and the
    file keeps every sample before it."""
    from wetmd.io.h5md import H5MDWriter
    from wetmd.simulation import run

    scene = Scene.from_dict({"system": {"n_particles": 200}, "run": {"t_unit": "time", "t_end": 0.05,
                                                                      "sample_interval": 0.01}})
    engine = MDEngine(scene, initial_state(scene))
    honest = engine.observables

    def observables():
        values = honest()
        if engine.time > 0.025:
            values["potential_energy"] = float("nan")
        return values

    monkeypatch.setattr(engine, "observables", observables)
    with H5MDWriter(tmp_path / "run.h5", scene, "md") as writer:
        with pytest.raises(SimulationError, match=r"non-finite potential_energy, energy_error, energy_drift at t = 0\.0299"):
            run(engine, scene, writer, progress=False)
    with RunFile(tmp_path / "run.h5") as result:
        assert len(result.observable("temperature")[0]) == 4  # t = 0, 0.01, 0.02 and the bad sample
