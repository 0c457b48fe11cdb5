"""The clustered reference gas: made by the event-driven engine, cached, tiled for large N."""

import numpy as np
import pytest
from helpers import CLUSTERED_REFERENCE as N_REF

from wetmd.analysis import Clusters
from wetmd.box import Box
from wetmd.clustered import clustered, clustered_size, reference_scene


@pytest.mark.slow
def test_reference_is_a_hard_sphere_state_at_one_and_a_half_t0(clustered_cache):
    scene, state = clustered(N_REF, reference=N_REF)
    assert state.time == pytest.approx(1.5 * scene.t0) and scene.periodic_z
    box = Box.of(scene)
    assert not len(box.pairs_within(state.positions, 1.0 - 1e-9))  # hard spheres
    dr = box.minimum_image(state.positions[state.bridges[:, 1]] - state.positions[state.bridges[:, 0]])
    assert len(state.bridges) > N_REF and np.all(np.linalg.norm(dr, axis=1) <= scene.rupture_distance * (1 + 1e-9))
    # the event-driven books: kinetic energy now = E_0 - dE * ruptures, exactly
    assert state.kinetic_energy() == pytest.approx(1.5 * N_REF * 45.0 - state.ruptures, abs=1e-6)
    files = list(clustered_cache.glob("reference-*.npz"))
    assert len(files) == 1
    stamp = files[0].stat().st_mtime_ns
    _, again = clustered(N_REF, reference=N_REF)  # from the cache
    assert files[0].stat().st_mtime_ns == stamp
    np.testing.assert_array_equal(again.positions, state.positions)
    np.testing.assert_array_equal(again.bridges, state.bridges)


@pytest.mark.slow
def test_the_cached_reference_serves_any_md_keys(clustered_cache, monkeypatch):
    """The event-driven engine reads no md key: a scene that differs only there (a new MD
    default) takes the cached state, and one that differs in a key it reads does not."""
    import wetmd.ed
    from wetmd.clustered import reference_state

    scene = reference_scene(N_REF)
    cached = reference_state(scene)

    def refuse(*args):
        raise AssertionError("the event-driven engine ran")

    monkeypatch.setattr(wetmd.ed, "EventDrivenEngine", refuse)
    other = reference_state(scene.replace(md={"adaptive_stiffness": not scene["md"]["adaptive_stiffness"],
                                              "stiffness": 2e5}))
    np.testing.assert_array_equal(other.positions, cached.positions)
    with pytest.raises(AssertionError, match="the event-driven engine ran"):
        reference_state(scene.replace(system={"seed": 2}))


@pytest.mark.slow
def test_tiling_copies_the_structure_per_particle(clustered_cache):
    """Two copies a side: 8 N particles in a box twice as wide (same phi); every bridge
    still shorter than d_c in the large box, each particle with as many bridges as its
    original, 8 times the energy, and every cluster of the small box that does not wrap
    around it found 8 times over."""
    small_scene, small = clustered(N_REF, reference=N_REF)
    scene, big = clustered(8 * N_REF, reference=N_REF)
    assert scene.n_particles == 8 * N_REF
    assert scene.box_length == pytest.approx(2 * small_scene.box_length, rel=1e-12)
    assert scene["system"]["volume_fraction"] == small_scene["system"]["volume_fraction"]
    box = Box.of(scene)
    dr = box.minimum_image(big.positions[big.bridges[:, 1]] - big.positions[big.bridges[:, 0]])
    assert np.all(np.linalg.norm(dr, axis=1) <= scene.rupture_distance * (1 + 1e-9))
    assert len(big.bridges) == 8 * len(small.bridges)
    counts = np.bincount(big.bridges.ravel(), minlength=big.n_particles).reshape(8, N_REF)
    assert np.all(counts == np.bincount(small.bridges.ravel(), minlength=N_REF)[None, :])
    assert big.kinetic_energy() == pytest.approx(8 * small.kinetic_energy(), rel=1e-12)
    assert big.ruptures == 8 * small.ruptures
    small_clusters = Clusters(Box.of(small_scene), 1.0).compute(small)
    big_clusters = Clusters(box, 1.0).compute(big)
    whole = small_clusters.masses[~small_clusters.percolating].tolist()
    for mass in set(whole):
        assert np.sum(big_clusters.masses == mass) >= 8 * whole.count(mass)


def test_sizes_must_tile_the_reference():
    assert clustered_size(1000) == 1024 and clustered_size(10_000) == 8192 and clustered_size(60_000) == 65536
    with pytest.raises(ValueError, match=r"clustered state of 1000 particles: allowed are 1024 k\^3 .* nearest is 1024"):
        clustered(1000)


def test_reference_scene_is_the_papers_gas_periodic():
    scene = reference_scene()
    assert scene.n_particles == 1024 and scene.periodic_z and scene["capillary"]["film"] == "thin"
    assert scene["system"]["volume_fraction"] == 0.0195 and scene.rupture_distance == 1.07
