"""The well law's exact rule, two bodies by hand: the event-driven square well at d_c.

The well law (docs/model.md) applies the event-driven square well inside the step: a
bridged pair that crosses d_c outward ruptures if its normal kinetic energy there,
mu v_n^2 / 2 (mu = m / 2 = 1/2), exceeds dE, and leaves with exactly dE less of it; else it
is reflected. Between d and d_c it feels no force, so a pair that starts bridged inside the
well and never touches cores flies freely to d_c: its outcome is exact to rounding.
"""

import numpy as np
import pytest

from conftest import few_body_scene, md_scene, pair_state
from wetmd.md import MDEngine
from wetmd.state import State

DC = 1.07


def well_scene(film="thin", **md):
    return few_body_scene(film=film, md={"force_law": "well", **md})


def leaving_pair(scene, radial_energy, tangential_energy, start=1.05):
    """A bridged pair at distance `start` < d_c, free inside the well, that reaches d_c with
    normal and tangential kinetic energies `radial_energy` and `tangential_energy` [dE]:
    placed by running the free flight back from the crossing."""
    mu = 0.5
    vn, vt = np.sqrt(2 * radial_energy / mu), np.sqrt(2 * tangential_energy / mu)
    crossing, velocity = np.array([DC, 0.0, 0.0]), np.array([vn, vt, 0.0])
    # |crossing - velocity s| = start: the flight time s back from d_c
    a, b, c = velocity @ velocity, crossing @ velocity, DC**2 - start**2
    s = (b - np.sqrt(b * b - a * c)) / a
    relative = crossing - velocity * s
    centre = np.full(3, scene.box_length / 2)
    x = np.array([centre - relative / 2, centre + relative / 2])
    v = np.array([-velocity / 2, velocity / 2])
    return State(x, v, scene.box_length, bridges=[(0, 1)]), s


@pytest.mark.parametrize("film", ["thin", "thick"])
@pytest.mark.parametrize("radial, tangential, ruptures", [
    (0.985, 0.48, 0), (1.015, 0.48, 1), (2.5, 3.0, 1), (0.2, 1.5, 0), (1.0 + 1e-6, 0.0, 1)])
def test_only_the_radial_energy_at_dc_decides(film, radial, tangential, ruptures):
    """E_r = 0.985 dE with E_t = 0.48 dE stays bound (a shell of width w = 0.02 would add
    c E_t = 0.036 * 0.48 = 0.017 dE and rupture it); 1.015 dE ruptures and leaves with
    E_r - dE = 0.015 dE beside the unchanged E_t. Momentum is unchanged, the books balance."""
    scene = md_scene(well_scene(film), force_law="well")
    state, flight = leaving_pair(scene, radial, tangential)
    engine = MDEngine(scene, state)
    engine.advance_to(flight + 0.004)  # just past d_c: no core reached yet
    final = engine.state()
    kinetic = final.kinetic_energy()
    assert final.ruptures == ruptures and len(final.bridges) == 1 - ruptures
    assert kinetic == pytest.approx(radial + tangential - ruptures, abs=1e-12)
    np.testing.assert_allclose(final.velocities.sum(axis=0), 0.0, atol=1e-13)
    obs = engine.observables()
    assert obs["kinetic_energy"] + obs["potential_energy"] + obs["dissipated_energy"] == pytest.approx(
        radial + tangential, abs=1e-12)
    # where the event-driven flight puts the pair: the crossing, then the new velocity
    relative = final.positions[1] - final.positions[0]
    vrel = final.velocities[1] - final.velocities[0]
    after = engine.time - flight
    crossing = relative - vrel * after
    assert np.linalg.norm(crossing) == pytest.approx(DC, abs=1e-12)
    normal = crossing / DC
    radial_after = 0.25 * (vrel @ normal) ** 2
    assert radial_after == pytest.approx(radial - 1.0 if ruptures else radial, abs=1e-12)
    assert (vrel @ normal > 0) == bool(ruptures)  # outward after a rupture, inward after a reflection


@pytest.mark.parametrize("level", range(0, 7))
def test_rupture_energy_and_criterion_at_every_stiffness_level(level):
    """The rule at d_c does not depend on the core: at each level the adaptive core uses,
    a pair leaving at 1.2 dE loses exactly dE, one at 0.8 dE is turned back."""
    scene = md_scene(well_scene(), force_law="well")
    for radial, ruptures in ((1.2, 1), (0.8, 0)):
        state, flight = leaving_pair(scene, radial, 0.1)
        engine = MDEngine(scene, state)
        engine._set_level(level)  # what the adaptive rule does at a sample
        assert engine.model.level == level and engine.model.stiffness == scene["md"]["stiffness"] / 2**level
        engine.advance_to(flight + 0.004)
        final = engine.state()
        assert final.ruptures == ruptures
        assert final.kinetic_energy() == pytest.approx(radial + 0.1 - ruptures, abs=1e-12)


COLLISIONS = [(4.0, 0.0), (5.0, 0.6), (2.3, 0.0), (3.1, 0.3), (6.7, 0.0), (10.0, 0.2)]
"""(relative speed, impact parameter [d]) of the two-body cases: from near the threshold (2)
to 10, head-on and oblique."""


def collision_error(scene, speed, impact):
    """|E_kin lost - dE| [dE] of one collision from 0.02 d apart, after the pair separated
    beyond d_c (before the periodic box brings it round again); one rupture asserted."""
    state = pair_state(scene, gap=1.02, speed=speed, impact=impact)
    engine = MDEngine(scene, state)
    engine.advance_to(0.02 / speed + 0.3)
    final = engine.state()
    assert final.ruptures == 1 and len(final.bridges) == 0
    np.testing.assert_allclose(final.velocities.sum(axis=0), 0.0, atol=1e-12)
    return abs(state.kinetic_energy() - final.kinetic_energy() - 1.0), state.kinetic_energy()


@pytest.mark.parametrize("film", ["thin", "thick"])
def test_collisions_at_the_default_step_lose_exactly_dE(film):
    """Head-on and oblique pairs at the default step (well law): one rupture each,
    E_kin' = E_kin - dE to the core's integration error, the rupture itself exact. Verlet
    at contact_time / 30 (the default) leaves up to 1e-3 of the collision's kinetic energy
    (the oblique contacts the most; its sign and size swing with the phase at which the
    contact ends); at contact_time / 240 the largest error is over ten times smaller
    (measured: 5.8e-3 against 3.3e-4 dE)."""
    scene = well_scene(film)
    default = [collision_error(scene, *case) for case in COLLISIONS]
    assert all(error < 1e-3 * kinetic for error, kinetic in default), default
    fine = [collision_error(md_scene(scene, dt_fraction=240), *case)[0] for case in COLLISIONS]
    assert max(fine) < max(e for e, _ in default) / 10, (default, fine)

