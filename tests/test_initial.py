"""Initial states: non-overlapping, exact temperature, zero momentum, reproducible."""

import numpy as np
import pytest

from wetmd.box import Box
from wetmd.initial import hard_sphere_state, initial_state
from wetmd.scene import Scene
from wetmd.state import State


@pytest.mark.parametrize("phi, boundaries", [(0.0195, "walls-z"), (0.156, "periodic"), (0.25, "walls-z")])
def test_packing_is_non_overlapping_and_inside(phi, boundaries):
    scene = Scene.from_dict({"system": {"n_particles": 3000, "volume_fraction": phi, "boundaries": boundaries}})
    state = initial_state(scene)
    box = Box.of(scene)
    assert len(box.pairs_within(state.positions, 1.0)) == 0
    assert state.positions.min() >= 0 and state.positions.max() < scene.box_length
    if boundaries == "walls-z":
        assert state.positions[:, 2].min() >= 0.5 and state.positions[:, 2].max() <= scene.box_length - 0.5


def test_velocities_exact_temperature_zero_momentum():
    scene = Scene.from_dict({"system": {"n_particles": 1000, "temperature": 12.5}})
    state = initial_state(scene)
    assert state.temperature() == pytest.approx(12.5, rel=1e-14)
    np.testing.assert_allclose(state.velocities.sum(axis=0), 0.0, atol=1e-10)
    # Maxwellian: per-component kurtosis 3 within sampling error (3000 samples: +-0.1)
    v = state.velocities.ravel() / state.velocities.std()
    assert abs(np.mean(v**4) - 3.0) < 0.3


def test_seeded_and_reproducible():
    scene = Scene.from_dict({"system": {"n_particles": 500}})
    a, b = initial_state(scene), initial_state(scene)
    np.testing.assert_array_equal(a.positions, b.positions)
    c = initial_state(scene.replace(system={"seed": 2}))
    assert not np.allclose(a.positions, c.positions)


def test_fcc_cluster_sites_bonds_and_energy():
    from wetmd.initial import fcc_cluster

    cluster = fcc_cluster(40.0, 1.1, 1.02, 0.5, np.random.default_rng(0))
    assert cluster.n_particles == 13 and len(cluster.bridges) == 36  # cuboctahedron: 12 + 24 bonds
    r = np.linalg.norm(cluster.positions[cluster.bridges[:, 0]] - cluster.positions[cluster.bridges[:, 1]], axis=1)
    np.testing.assert_allclose(r, 1.02, rtol=1e-12)
    assert cluster.kinetic_energy() == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(cluster.velocities.sum(axis=0), 0, atol=1e-12)
    with pytest.raises(ValueError, match=r"spacing = 0.9: cores would overlap"):
        fcc_cluster(40.0, 1.1, 0.9, 0.5, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"radius = 12"):
        fcc_cluster(40.0, 12, 1.02, 0.5, np.random.default_rng(0))


def test_hard_sphere_state_moves_overlaps_to_contact_and_ruptures_bridges_beyond_dc():
    """Two overlapping cores (r = 0.98 d) end at contact, moved symmetrically (centre of
    mass kept, velocities untouched); a bridge at 1.075 d > d_c = 1.07 ruptures with its
    dE booked; the bridge at contact stays; a hard-sphere state comes back as it was."""
    scene = Scene.from_dict({"system": {"n_particles": 4, "volume_fraction": 0.001}, "capillary": {"film": "thick"}})
    c = scene.box_length / 2
    x = np.array([[c, c, c], [c + 0.98, c, c], [c, c + 5.0, c], [c + 1.075, c + 5.0, c]])
    v = np.arange(12.0).reshape(4, 3)
    state = State(x, v, scene.box_length, bridges=[(0, 1), (2, 3)], ruptures=7, dissipated=7.0)
    out, moved, ruptured = hard_sphere_state(state, scene)
    assert (moved, ruptured) == (1, 1)
    assert np.linalg.norm(out.positions[1] - out.positions[0]) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(out.positions[:2].mean(axis=0), x[:2].mean(axis=0), atol=1e-12)
    np.testing.assert_array_equal(out.velocities, v)
    assert out.bridges.tolist() == [[0, 1]] and out.ruptures == 8 and out.dissipated == pytest.approx(8.0)
    again, moved, ruptured = hard_sphere_state(out, scene)
    assert (moved, ruptured) == (0, 0)
    np.testing.assert_array_equal(again.positions, out.positions)
