"""A hard-sphere (event-driven) state continued by the soft-core MD at its temperature."""

import numpy as np
import pytest
from helpers import cluster_scene

from wetmd.handoff import soft_sphere_state
from wetmd.initial import fcc_cluster
from wetmd.md import MDEngine

TEMPERATURE = 0.05  # [dE]: clustered-gas cold, so that no bridge ruptures (rate ~ exp(-dE / T))
SPACING = 1.035  # [d]: mid-well, where the thin film's bridge exerts no force and the cores do not touch
RADIUS = 3.1  # [d]: 141 particles


def cold_cluster(**md):
    """The bridged fcc cluster of RADIUS at SPACING with T = TEMPERATURE, and its scene: the
    shell law (its MD holds energy in the cores and on the shell, the most to relax), unless
    `md` says otherwise."""
    scene, probe = cluster_scene(RADIUS, SPACING, 1.0, seed=5, **{"force_law": "shell", **md})
    kinetic = 1.5 * probe.n_particles * TEMPERATURE
    return scene, fcc_cluster(scene.box_length, RADIUS, SPACING, kinetic, np.random.default_rng(5))


def mean_temperature(scene, state, samples=40, skip=8, interval=0.25) -> float:
    """The MD's kinetic temperature [dE], averaged over samples `skip`..`samples` (after
    the first 2 time units) of a run from `state`; no rupture allowed on the way."""
    engine = MDEngine(scene, state.copy())
    temperatures = []
    for k in range(1, samples + 1):
        engine.advance_to(state.time + k * interval)
        obs = engine.observables()
        temperatures.append(2.0 * obs["kinetic_energy"] / (3.0 * state.n_particles))
    assert obs["rupture_count"] == 0
    return float(np.mean(temperatures[skip:]))


@pytest.mark.slow
def test_soft_sphere_state_keeps_a_bridged_clusters_temperature():
    """A bridged fcc cluster at T = 0.05 dE with every pair mid-well holds no MD potential
    energy. As it is, the MD moves 8 % of its kinetic energy into core overlaps and
    stretched bridges within a few cage times (measured 0.918 T); scaled by
    `soft_sphere_state`, T stays within 2 % (measured 0.992), and the energy it added,
    (factor^2 - 1) E_kin, is the kinetic energy the unscaled run lost, within 2 %. The
    relaxation runs 60 cage times, not the default 20: in a cluster this small E_pot swings
    between 0.03 and 0.13 E_kin from sample to sample, and 20 cage times' mean of it is off
    by 0.01-0.02 (N = 141; a gas of thousands averages itself)."""
    scene, cluster = cold_cluster(adaptive_stiffness=True, thin_shell="outside")
    matched, factor = soft_sphere_state(cluster, scene, cage_times=60, reads=60)
    as_it_is = mean_temperature(scene, cluster) / TEMPERATURE
    kept = mean_temperature(scene, matched) / TEMPERATURE
    assert as_it_is < 0.95
    assert kept == pytest.approx(1.0, abs=0.02)
    assert factor**2 - 1 == pytest.approx(1 - as_it_is, abs=0.02)
    np.testing.assert_array_equal(matched.positions, cluster.positions)
    np.testing.assert_array_equal(matched.bridges, cluster.bridges)


@pytest.mark.slow
def test_soft_sphere_state_refuses_a_state_the_md_holds_more_energy_in():
    """Bridged pairs at 1.06 d lie in the thin-film shell inside d_c ([1.05, 1.07]), each
    holding part of dE in the MD: far more than the cluster's kinetic energy."""
    scene, probe = cluster_scene(1.1, 1.06, 0.01, seed=5, force_law="shell", thin_shell="inside")
    with pytest.raises(ValueError, match="holds E_pot = .* more than the relaxed MD stores"):
        soft_sphere_state(probe, scene)
    probe.velocities[:] = 0.0
    with pytest.raises(ValueError, match="the state's temperature is 0.0; a state at rest"):
        soft_sphere_state(probe, scene)


@pytest.mark.slow
def test_soft_sphere_state_adds_nothing_to_a_state_the_md_has_relaxed():
    """An MD state already carries the potential energy its cores and shells hold at its
    temperature: the factor is 1 to within the fluctuation of that energy at one instant
    (in this cluster E_pot swings between 0.03 and 0.13 E_kin from one time unit to the
    next: the factor within 2 %), where the hard-sphere state's is 1.04 (relaxed over 60
    cage times, as above)."""
    scene, cluster = cold_cluster(adaptive_stiffness=True, thin_shell="outside")
    matched, unrelaxed = soft_sphere_state(cluster, scene, cage_times=60, reads=60)
    engine = MDEngine(scene, matched)
    engine.advance_to(3.0)
    relaxed = engine.state()
    _, factor = soft_sphere_state(relaxed, scene, cage_times=60, reads=60)
    assert factor == pytest.approx(1.0, abs=0.02) and unrelaxed > 1.03
