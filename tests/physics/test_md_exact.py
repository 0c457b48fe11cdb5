"""The MD's exact rules, two bodies by hand: the well law's rupture rule at d_c, and the
adaptive core's contacts, which keep the stiffness they began with.

The well law (docs/model.md) applies the event-driven square well inside the step: a
bridged pair that crosses d_c outward ruptures if its normal kinetic energy there,
mu v_n^2 / 2 (mu = m / 2 = 1/2), exceeds dE, and leaves with exactly dE less of it; else it
is reflected. Between d and d_c it feels no force, so a pair that starts bridged inside the
well and never touches cores flies freely to d_c: its outcome is exact to rounding.
"""

import numpy as np
import pytest
from helpers import few_body_scene, md_scene, pair_state

from wetmd.md import MDEngine
from wetmd.md.engine import ADAPT_STEPS
from wetmd.md.model import MDModel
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
        engine = MDEngine(scene, state, level=level)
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


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_collisions_at_the_defaults_lose_exactly_dE(film):
    """Head-on and oblique pairs at the defaults (the well law, the adaptive core, dt = t_c /
    30), relative speeds from near the threshold to 10: one rupture each and E_kin' = E_kin
    - dE to 1e-7 dE (measured: 3e-13 head-on, 2e-8 oblique, where the step's trapezoid of
    the core force along the line of centres and the kicks' differ at third order): the
    rupture is exact, and the core's contact is paid the work velocity Verlet missed where
    it began and where it ended (its force's slope jumps there), which at t_c / 30 was
    up to 1e-3 of the collision's kinetic energy (5.8e-3 dE)."""
    scene = few_body_scene(film=film)
    model = MDModel.of(scene)
    assert model.force_law == "well" and model.adaptive_stiffness  # the defaults
    errors = [collision_error(scene, *case)[0] for case in COLLISIONS]
    assert max(errors) < 1e-7, errors


@pytest.mark.slow
def test_an_event_beside_a_core_contact_keeps_the_books():
    """Three particles: 0 bridged to 1 and 2 at 1.03 d, 1 and 2 driven at it from either side
    at 0.2-1 d/tau with sideways offsets, at the softest level (5): a pair's event at d_c
    falls in steps where 0's cores touch the other. With the event's first-order share paid
    back, E_kin + E_diss once all cores are apart is E_0 to 1e-4 dE over 20 such runs
    (measured 1.2e-5; 2.9e-2 without it, 5.8e-2 before the contacts were paid)."""
    rng = np.random.default_rng(1)
    scene = few_body_scene(n=3)
    c = scene.box_length / 2
    worst, apart = 0.0, 0
    for _ in range(20):
        x = np.array([[c, c, c], [c - 1.03, c + rng.uniform(-0.3, 0.3), c], [c + 1.03, c + rng.uniform(-0.3, 0.3), c]])
        v = np.array([[0.0, 0, 0], [rng.uniform(0.2, 1), 0, 0], [-rng.uniform(0.2, 1), 0, 0]])
        v -= v.mean(axis=0)
        state = State(x, v, scene.box_length, bridges=[(0, 1), (0, 2)])
        engine = MDEngine(scene, state, level=5)
        engine.advance_to(0.5)
        obs, final = engine.observables(), engine.state()
        gaps = [np.linalg.norm(final.positions[a] - final.positions[b]) for a, b in ((0, 1), (0, 2), (1, 2))]
        if min(gaps) > 1.0:
            apart += 1
            worst = max(worst, abs(obs["kinetic_energy"] + obs["dissipated_energy"] - state.kinetic_energy()))
    assert apart >= 10 and worst < 1e-4, (apart, worst)


def three_body_books(x, v, duration=0.15):
    """|E_kin + E_pot + E_diss - E_0| [dE] of three particles (0 bridged to 1) at the
    softest level (5) after `duration`, or None where cores still touch then."""
    scene = few_body_scene(n=3)
    c = scene.box_length / 2
    v = v - v.mean(axis=0)
    state = State(c + x, v, scene.box_length, bridges=[(0, 1)])
    engine = MDEngine(scene, state, level=5)
    start = engine.observables()
    engine.advance_to(duration)
    end, final = engine.observables(), engine.state()
    gaps = [np.linalg.norm(final.positions[a] - final.positions[b]) for a, b in ((0, 1), (0, 2), (1, 2))]
    if min(gaps) <= 1.0:
        return None
    books = [o["kinetic_energy"] + o["potential_energy"] + o["dissipated_energy"] for o in (start, end)]
    return abs(books[1] - books[0])


@pytest.mark.slow
def test_a_contact_begun_in_a_step_with_an_event_is_paid_from_where_it_began():
    """Pair (0, 1) bridged, leaving at 0.3 d/tau toward d_c; 2 hits 0 head-on from the other
    side at 1 d/tau, the crossing swept over 60 phases of the contact. Where 0's event at d_c
    and its contact with 2 fall in one step, the contact's missed work is computed from the
    pair's distance before the drift, which the event's shift moved: E_kin + E_pot + E_diss
    once the cores are apart is E_0 to 1e-5 dE (measured 1.4e-6; 5.3e-4 with the shift left
    out of that distance)."""
    u, w, gap = 0.3, 1.0, 0.005
    errors = []
    for phase in np.linspace(0.0, 1.0, 60):
        r01 = DC - u * (gap / w + phase * 0.03)
        x = np.array([[0.0, 0, 0], [r01, 0, 0], [-1.0 - gap, 0.05, 0]])
        v = np.array([[0.0, 0, 0], [u, 0, 0], [w, 0, 0]])
        errors.append(three_body_books(x, v))
    errors = [e for e in errors if e is not None]
    assert len(errors) >= 50 and max(errors) < 1e-5, (len(errors), max(errors))


@pytest.mark.slow
def test_a_slow_event_beside_a_core_push_keeps_the_books():
    """Pair (0, 1) bridged, leaving slowly (0.002-0.01 d/tau) as 2 hits 0 at 65 degrees to the
    line of centres (its push opens the pair), the crossing swept over 21 phases around the
    contact's start. The event turns the pair's velocities at its own time (the kicked ones
    carried back by the forces): E_kin + E_pot + E_diss once the cores are apart is E_0 to
    3e-5 dE (measured 1.0e-5). Turning the kicked velocities left a first-order debt larger
    than the slow pair's normal motion holds, which the step kept: 4.3e-4 here, and +0.8 %
    of E_kin per 0.25 t0 in a clustered thick-film gas."""
    th = np.radians(65.0)
    n = np.array([np.cos(th), np.sin(th), 0.0])
    w, gap = 1.0, 0.004
    errors = []
    for u in (0.002, 0.005, 0.01):
        for phase in np.linspace(-0.01, 0.02, 21):
            x = np.array([[0.0, 0, 0], [DC - u * (gap / w + phase), 0, 0], (1.0 + gap) * n])
            v = np.array([[0.0, 0, 0], [u, 0, 0], -w * n])
            errors.append(three_body_books(x, v))
    errors = [e for e in errors if e is not None]
    assert len(errors) >= 50 and max(errors) < 3e-5, (len(errors), max(errors))


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_bound_pair_at_the_defaults_keeps_its_energy_and_runs_to_the_end(film, tmp_path):
    """Head-on at 0.5 dE, bound: 3 time units through the run loop at the defaults (the drift
    check once stopped this run where the pair turns); no rupture, and with the cores apart
    the pair's energy is its own to rounding (every contact paid its missed work; inside a
    contact velocity Verlet's energy swings by up to 1.4e-3 dE at this level and returns)."""
    from wetmd.io.h5md import H5MDWriter
    from wetmd.simulation import run

    scene = few_body_scene(film=film, run={"t_end": 3.0, "sample_interval": 0.01})  # the defaults: shell law
    state = pair_state(scene, gap=1.02, speed=np.sqrt(2.0))  # mu v^2 / 2 = 0.5 dE
    engine = MDEngine(scene, state)
    with H5MDWriter(tmp_path / "bound.h5md", scene, "md") as writer:
        summary = run(engine, scene, writer, progress=False)
    assert summary.ruptures == 0 and summary.bridges == 1
    while np.linalg.norm(np.diff(engine.state().positions, axis=0)) < 1.0:  # on to the cores' parting
        engine.advance_to(engine.time + 0.005)
    obs = engine.observables()
    assert engine.model.force_law == "well" and obs["potential_energy"] == 0.0
    assert abs(obs["kinetic_energy"] - 0.5) < 1e-9


def test_a_contact_spanning_a_change_of_stiffness_stays_elastic():
    """A bound pair (0.5625 dE) whose cores touch when the core is softened four times:
    the contact keeps its stiffness, so it ends with the kinetic energy it began with
    (to the integrator's error), and nothing is booked as dissipated. Softening the core
    under the contact used to take the energy stored in it."""
    scene = md_scene(well_scene(adaptive_stiffness=True), force_law="well", dt_fraction=60)
    state = pair_state(scene, gap=1.001, speed=1.5)
    engine = MDEngine(scene, state, level=0)
    t_c = engine.model.contact_time
    engine.advance_to(0.5 * t_c)  # mid-contact
    stored = engine.observables()["potential_energy"]
    assert stored > 0.1
    engine._set_level(4)  # what the rule does: k / 16, dt * 4 (the contact then runs at contact_time / 15)
    engine.advance_to(0.5 * t_c + 0.1)  # the contact over, the pair apart
    final = engine.state()
    obs = engine.observables()
    assert obs["potential_energy"] == 0.0 and obs["dissipated_energy"] == 0.0 and final.ruptures == 0
    # softened under the contact, the core would have lost 15/16 of `stored`; latched, only
    # the coarser step's integration error remains
    assert abs(final.kinetic_energy() - state.kinetic_energy()) < 0.05 * stored
    # a contact that begins after the change takes the new stiffness: it lasts 2^2 longer
    assert engine.model.stiffness == scene["md"]["stiffness"] / 16


def ruptured_pair_run(sample_times):
    """A head-on pair (1.21 dE) that ruptures, run through `sample_times` with the run loop's
    synchronisation at each: its temperature falls by six, so the adaptive core softens
    (floor 0.01 dE) on the engine's clock."""
    scene = well_scene(adaptive_floor=0.01)  # no bump to limit the level: the floor's 0.01 dE does
    engine = MDEngine(scene, pair_state(scene, gap=1.02, speed=2.2))
    start = engine.model.level
    for t in sample_times:
        engine.advance_to(t)
        engine.observables()
        engine.synchronize()
    return engine, start


def test_two_sample_intervals_give_the_same_trajectory():
    """The adaptive rule runs on the engine's clock (every ADAPT_STEPS steps), not at the
    samples: sampling every 0.05 or every 0.37 time units gives the same levels at the same
    steps, and the same positions and velocities bit for bit."""
    fine, start = ruptured_pair_run(np.arange(1, 41) * 0.05)
    coarse, _ = ruptured_pair_run([0.37, 0.74, 1.11, 1.48, 1.85, 2.0])
    assert fine.model.level > start  # the rule did act on the way
    assert fine.steps_taken == coarse.steps_taken > ADAPT_STEPS
    assert fine.model.level == coarse.model.level and fine.time == coarse.time
    a, b = fine.state(), coarse.state()
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.velocities, b.velocities)


def test_a_continuation_keeps_its_source_level(tmp_path):
    """A state from an MD run records its core's stiffness; an engine built from it (or from
    the run file's last snapshot) starts at the source's level, not at the scene's core."""
    from wetmd.io.h5md import H5MDWriter, read_initial_state
    from wetmd.simulation import run

    scene = few_body_scene(md={"adaptive_floor": 0.01}, run={"t_end": 2.0, "sample_interval": 0.5, "snapshots": 2})
    source = MDEngine(scene, pair_state(scene, gap=1.02, speed=2.2))
    with H5MDWriter(tmp_path / "source.h5md", scene, "md") as writer:
        run(source, scene, writer, progress=False)
    assert source.model.level > 0
    assert MDEngine(scene, source.state()).model.level == source.model.level
    continued = read_initial_state(tmp_path / "source.h5md", scene, index=-1)
    assert continued.stiffness == source.model.stiffness
    assert MDEngine(scene, continued).model.level == source.model.level


@pytest.mark.slow
@pytest.mark.parametrize("seed", [5, 6])
def test_a_cold_bridged_cluster_keeps_its_energy_at_the_defaults(seed):
    """141 particles of a bridged fcc cluster at 1.035 d (mid-well), T = 0.05 dE: no bridge
    can rupture (dE is twenty times the thermal energy), so E_kin + E_pot must stay what it
    was over 32 time units while the adaptive core softens to its floor (level 5). Every
    contact keeps its latched stiffness and is paid its missed work; an event at d_c
    beside a core force is paid velocity Verlet's first-order share back (without it the
    energy random-walked by 1-4 % here; measured now within 6e-4 at every sample, six
    seeds)."""
    from helpers import cluster_scene

    from wetmd.initial import fcc_cluster

    scene, probe = cluster_scene(3.1, 1.035, 1.0, seed=5)
    state = fcc_cluster(scene.box_length, 3.1, 1.035, 1.5 * probe.n_particles * 0.05, np.random.default_rng(seed))
    engine = MDEngine(scene, state)
    energies = []
    for t in np.arange(1.0, 33.0):
        engine.advance_to(t)
        obs = engine.observables()
        energies.append(obs["kinetic_energy"] + obs["potential_energy"])
        assert obs["rupture_count"] == 0 and obs["dissipated_energy"] == 0.0
    assert engine.model.force_law == "well" and engine.model.level == 5  # the rule did soften the core
    initial = state.kinetic_energy()
    assert max(abs(e - initial) for e in energies) < 2e-3 * initial


def test_two_events_of_one_particle_in_one_step_are_applied_in_turn():
    """Particle 0 at rest between 1 and 2, bridged to both at 1.06 d, the outer two leaving
    at u = 1.5 (mu u^2 / 2 = 0.5625 dE): both pairs reach d_c in the same step. In turn
    (row order: pair (0, 1) first) the first is reflected, 0 takes -u and 1 stops; then
    pair (0, 2) leaves at 2u, mu (2u)^2 / 2 = 2.25 dE > dE, and ruptures with (9 - 4)^(1/2):
    0 ends at -(u - (3 - 5^(1/2)) / 2), 2 at u - (3 - 5^(1/2)) / 2, and E_kin + dE = 2.25 dE
    exactly. The two impulses summed from the same velocities would have stopped all three
    (E_kin = 0, no rupture)."""
    scene = md_scene(few_body_scene(n=3, md={"force_law": "well"}), force_law="well")
    c = scene.box_length / 2
    u = 1.5
    x = np.array([[c, c, c], [c - 1.06, c, c], [c + 1.06, c, c]])
    v = np.array([[0.0, 0, 0], [-u, 0, 0], [u, 0, 0]])
    engine = MDEngine(scene, State(x, v, scene.box_length, bridges=[(0, 1), (0, 2)]))
    engine.advance_to(0.01 / (2 * u) * 2 + 0.003)  # past the crossing, before 0 reaches 1
    final = engine.state()
    kick = (3.0 - np.sqrt(5.0)) / 2
    np.testing.assert_allclose(final.velocities[:, 0], [-(u - kick), 0.0, u - kick], rtol=0, atol=1e-12)
    assert final.ruptures == 1 and final.bridges.tolist() == [[0, 1]]
    assert final.kinetic_energy() + final.ruptures * 1.0 == pytest.approx(2.25, abs=1e-12)
