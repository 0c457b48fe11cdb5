"""Event-driven engine: two- and three-body outcomes computed by hand (docs/model.md rules)."""

import numpy as np
import pytest
from helpers import few_body_scene, pair_state

from wetmd.ed import EventDrivenEngine
from wetmd.state import State

DC = 1.07


def run(scene, state, t):
    engine = EventDrivenEngine(scene, state)
    engine.advance_to(t)
    assert engine.validate() == []
    return engine, engine.state()


def relative_velocity(state):
    return state.velocities[1] - state.velocities[0]


def hand_outcome(v_rel, contact_normal, rupture_energy=1.0):
    """Thin film, by hand: elastic reflection at contact, flight to d_c, rupture or not.

    Returns the relative velocity after the pair leaves d_c (None if it stays bound).
    """
    n1 = contact_normal
    v = v_rel - 2 * np.dot(v_rel, n1) * n1
    # free flight from r = n1 (|r| = d) to |r + v t| = d_c
    b, a, c = np.dot(n1, v), np.dot(v, v), 1.0 - DC**2
    t = (-b + np.sqrt(b * b - a * c)) / a
    n2 = (n1 + v * t) / DC
    vn = np.dot(v, n2)
    if vn * vn / 4 <= rupture_energy:
        return None
    return v + (np.sqrt(vn * vn - 4 * rupture_energy) - vn) * n2


@pytest.mark.parametrize("film", ["thin", "thick"])
def test_head_on_above_threshold_loses_exactly_dE(film):
    scene = few_body_scene(film=film)
    speed = 4.0  # mu v^2 / 2 = 4 dE
    engine, state = run(scene, pair_state(scene, gap=1.5, speed=speed), t=2.0)
    v = relative_velocity(state)
    assert v[0] == pytest.approx(np.sqrt(speed**2 - 4.0), rel=1e-12)  # separating along +x
    assert np.abs(v[1:]).max() == 0.0
    assert np.abs(state.velocities.sum(axis=0)).max() < 1e-14
    assert state.ruptures == 1 and len(state.bridges) == 0
    assert state.kinetic_energy() == pytest.approx(speed**2 / 4 - 1.0, rel=1e-13)


@pytest.mark.parametrize("film", ["thin", "thick"])
def test_head_on_below_threshold_stays_bound_forever(film):
    scene = few_body_scene(film=film)
    speed = 1.5  # mu v^2 / 2 = 0.5625 dE < dE
    engine = EventDrivenEngine(scene, pair_state(scene, gap=1.2, speed=speed))
    for t in np.linspace(1.0, 60.0, 12):
        engine.advance_to(t)
        state = engine.state()
        r = np.linalg.norm(engine.box.minimum_image(state.positions[1] - state.positions[0]))
        assert 1.0 - 1e-12 <= r <= DC + 1e-12
        assert abs(relative_velocity(state)[0]) == pytest.approx(speed, rel=1e-12)
        assert state.bridges.tolist() == [[0, 1]] and state.ruptures == 0
        assert engine.validate() == []
    # about 60 / (2 * 0.07 / 1.5) = 640 round trips in the well
    assert engine.events > 1000


def test_oblique_collision_matches_hand_calculation():
    scene = few_body_scene()
    speed, impact = 4.0, 0.6
    state0 = pair_state(scene, gap=2.0, speed=speed, impact=impact)
    engine, state = run(scene, state0, t=2.0)
    v_rel0 = relative_velocity(state0)
    contact_normal = np.array([np.sqrt(1 - impact**2), impact, 0.0])  # r_1 - r_0 at contact, |.| = d
    expected = hand_outcome(v_rel0, contact_normal)
    np.testing.assert_allclose(relative_velocity(state), expected, rtol=1e-11, atol=1e-12)
    assert state.ruptures == 1
    np.testing.assert_allclose(state.velocities.sum(axis=0), 0.0, atol=1e-14)
    assert state.kinetic_energy() == pytest.approx(speed**2 / 4 - 1.0, rel=1e-12)


def test_grazing_orbit_stays_bound():
    # normal kinetic energy at d_c: mu v^2 (1 - b^2 / d_c^2) / 2 = 0.847 dE < dE: orbiting, never ruptures
    scene = few_body_scene()
    speed, impact = 4.0, 0.95
    engine = EventDrivenEngine(scene, pair_state(scene, gap=2.0, speed=speed, impact=impact))
    engine.advance_to(30.0)
    state = engine.state()
    assert state.ruptures == 0 and state.bridges.tolist() == [[0, 1]]
    assert state.kinetic_energy() == pytest.approx(speed**2 / 4, rel=1e-12)
    # angular momentum about the centre of mass is conserved by every event
    dr = engine.box.minimum_image(state.positions[1] - state.positions[0])
    lz = np.cross(dr, relative_velocity(state))[2]
    assert abs(lz) == pytest.approx(speed * impact, rel=1e-10)


@pytest.mark.parametrize("speed, film, ruptures", [(10.0, "thick", 1), (10.0, "thin", 0), (4.0, "thick", 0)])
def test_pass_between_d_and_dc(speed, film, ruptures):
    """Closest approach b = 1.03: the thin film never touches; the thick film forms a bridge.

    Thick film: the pair leaves d_c with mu v_n^2 / 2 = mu v^2 (1 - b^2 / d_c^2) / 2
    (angular momentum conserved in the flat well): 1.84 dE at v = 10 (ruptures, loses
    dE), 0.29 dE at v = 4 (reflected: captured).
    """
    scene = few_body_scene(film=film)
    impact = 1.03
    state0 = pair_state(scene, gap=3.0, speed=speed, impact=impact)
    engine, state = run(scene, state0, t=1.5)
    assert state.ruptures == ruptures
    lost = state0.kinetic_energy() - state.kinetic_energy()
    assert lost == pytest.approx(float(ruptures), abs=1e-12)
    if film == "thin":
        np.testing.assert_array_equal(state.velocities, state0.velocities)
        assert len(state.bridges) == 0
    if film == "thick" and ruptures:
        v = state0.velocities[1] - state0.velocities[0]
        t_exit = (3.0 + np.sqrt(DC**2 - impact**2)) / speed  # along-line distance to the exit point
        r_exit = np.array([3.0, impact, 0]) + v * t_exit
        n = r_exit / np.linalg.norm(r_exit)
        vn = v @ n
        expected = v + (np.sqrt(vn**2 - 4.0) - vn) * n
        np.testing.assert_allclose(relative_velocity(state), expected, rtol=1e-10)
    if film == "thick" and not ruptures:
        assert state.bridges.tolist() == [[0, 1]]


def test_third_particle_frees_bound_dimer():
    """Collinear, by hand: C hits B of the resting dimer A-B, B hits A, A-B ruptures.

    A (x = 0) and B (x = 1.03) rest, bridged; C comes from x = 3 at -6. Elastic equal
    masses swap velocities: C->B (B-C bridge forms), B->A (A leaves at -6); the A-B
    bridge ruptures with relative speed sqrt(36 - 4) and B-C stays bound.
    """
    scene = few_body_scene(n=3)
    c = scene.box_length / 2
    x = np.array([[c - 1.5, c, c], [c - 0.47, c, c], [c + 1.5, c, c]])
    v = np.array([[0.0, 0, 0], [0, 0, 0], [-6.0, 0, 0]])
    engine, state = run(scene, State(x, v, scene.box_length, bridges=[(0, 1)]), t=1.0)
    dvn = np.sqrt(32.0) - 6.0  # change of the A-B normal relative speed at rupture
    assert state.velocities[0, 0] == pytest.approx(-6.0 - dvn / 2, rel=1e-12)
    # B and C swap velocities at every bounce inside their well: compare as a set
    np.testing.assert_allclose(sorted(state.velocities[1:, 0]), [dvn / 2, 0.0], atol=1e-13)
    np.testing.assert_allclose(state.velocities[:, 1:], 0.0, atol=0)
    assert state.bridges.tolist() == [[1, 2]]
    assert state.ruptures == 1
    assert state.kinetic_energy() == pytest.approx(18.0 - 1.0, rel=1e-13)


def test_restitution_at_the_core():
    # e = 0.5, v = 6: after the core v = 3, mu v^2 / 2 = 2.25 dE, ruptures: final sqrt(9 - 4)
    scene = few_body_scene(contact={"restitution": 0.5})
    engine, state = run(scene, pair_state(scene, gap=1.5, speed=6.0), t=1.0)
    assert relative_velocity(state)[0] == pytest.approx(np.sqrt(5.0), rel=1e-12)
    assert state.dissipated == pytest.approx(0.25 * 36 * 0.75 + 1.0, rel=1e-13)
    assert engine.energy_error() == pytest.approx(0.0, abs=1e-14)


def test_wall_reflection():
    scene = few_body_scene(n=2, boundaries="walls-z")
    length = scene.box_length
    x = np.array([[2.0, 2.0, 2.0], [8.0, 8.0, length - 2.0]])
    v = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 2.0]])
    engine, state = run(scene, State(x, v, length), t=2.0)
    # particle 0 reaches z = 0.5 at t = 1.5, particle 1 reaches L - 0.5 at t = 0.75
    np.testing.assert_allclose(state.positions[:, 2], [1.0, length - 0.5 - 2.0 * 1.25], rtol=1e-13)
    np.testing.assert_array_equal(state.velocities[:, 2], [1.0, -2.0])


def test_collision_across_the_periodic_face():
    scene = few_body_scene()
    length = scene.box_length
    x = np.array([[0.6, 5.0, 5.0], [length - 0.6, 5.0, 5.0]])  # 1.2 apart through x = 0
    v = np.array([[-2.0, 0, 0], [2.0, 0, 0]])
    engine, state = run(scene, State(x, v, length), t=1.0)
    assert state.ruptures == 1
    np.testing.assert_allclose(state.velocities[:, 0], [np.sqrt(12) / 2, -np.sqrt(12) / 2], rtol=1e-12)
    # the collision happened at x = 0.5 / L - 0.5 (t = 0.05): the wrapped copies separate again
    assert state.images[:, 0].tolist() == [0, 0]
