"""Event-driven engine on many-particle gases: invariants and the early cooling law."""

import numpy as np
import pytest

from wetmd.ed import EventDrivenEngine
from wetmd.initial import initial_state
from wetmd.scene import Scene


def gas_scene(n, film="thin", boundaries="walls-z", phi=0.0195, **sections):
    data = {
        "system": {"n_particles": n, "volume_fraction": phi, "boundaries": boundaries},
        "capillary": {"film": film},
    }
    data.update(sections)
    return Scene.from_dict(data)


@pytest.mark.slow
@pytest.mark.parametrize(
    "film, boundaries, phi", [("thin", "walls-z", 0.0195), ("thick", "periodic", 0.0195), ("thin", "periodic", 0.156)]
)
def test_invariants_over_many_events(film, boundaries, phi):
    scene = gas_scene(600, film, boundaries, phi)
    state = initial_state(scene)
    engine = EventDrivenEngine(scene, state)
    momentum = state.velocities.sum(axis=0)
    t = 0.0
    while engine.events < 200_000:
        t += 2.0
        engine.advance_to(t)
        assert abs(engine.energy_error()) < 1e-9
    assert engine.validate() == []
    assert engine.rupture_count() > 1000
    final = engine.state()
    if boundaries == "periodic":  # walls exchange momentum in z
        np.testing.assert_allclose(final.velocities.sum(axis=0), momentum, atol=1e-9)
    else:
        np.testing.assert_allclose(final.velocities[:, :2].sum(axis=0), momentum[:2], atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_early_cooling_law(film):
    """T(t) = T0 (1 - t/t0)^2 for t < t0/2 at N = 2000, phi = 1.95 %, T0 = 45.

    Tolerance 4 % of T: statistical noise at N = 2000 is below 1 % (about 4e4
    ruptures by t0/2); the rest is the Enskog collision rate's molecular-chaos and
    Maxwellian assumptions, which the paper's Fig. 3 shows to hold to a few percent.
    """
    scene = gas_scene(2000, film)
    engine = EventDrivenEngine(scene, initial_state(scene))
    t0 = scene.t0
    for fraction in (0.1, 0.2, 0.3, 0.4, 0.5):
        engine.advance_to(fraction * t0)
        measured = engine.state().temperature() / scene["system"]["temperature"]
        assert measured == pytest.approx((1 - fraction) ** 2, rel=0.04), fraction
    assert abs(engine.energy_error()) < 1e-10
