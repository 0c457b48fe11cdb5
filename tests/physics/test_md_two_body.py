"""MD engine, two and three bodies: energy lost per rupture, bound pairs, thick-film passes.

Outcomes by hand (docs/model.md): a pair with normal kinetic energy mu v^2 / 2 > dE
separates with mu v'^2 / 2 = mu v^2 / 2 - dE (m = 1, mu = 1/2: v'^2 = v^2 - 4 dE);
below that it stays bound. The MD reaches this as dt -> 0 as dt^2: the smooth shell law
by itself, the laws whose forces jump (constant, Willett, Rabinovich) with the work their
steps miss at each crossing paid back.
These are the laws with a bridge potential (shell, constant, Willett, Rabinovich), the core held at the
scene's stiffness (`fixed_core_scene`) so that the step they set is the step taken. The
default well law and adaptive core, at every level the core uses, are tested in
test_md_exact.py.
"""

import itertools

import numpy as np
import pytest
from helpers import few_body_scene, md_scene, pair_state

from wetmd.errors import SimulationError
from wetmd.md import MDEngine
from wetmd.md.model import MDModel
from wetmd.state import State

LAWS = ["shell", "constant", "willett", "rabinovich"]


def fixed_core_scene(n=2, film="thin", capillary=None, **md):
    """`few_body_scene` with the core held at the scene's stiffness, the shell law unless
    `md` names another, and `md` keys set."""
    sections = {"capillary": capillary} if capillary else {}
    return few_body_scene(n=n, film=film, md={"adaptive_stiffness": False, "force_law": "shell", **md}, **sections)
SPEEDS = [2.3, 3.1, 4.4, 5.2, 6.7, 8.3]


def energy_lost(film, law, speed, dt_fraction, **md):
    """Head-on pair from 0.02 d apart: kinetic energy lost [dE] and ruptures after separation."""
    scene = md_scene(fixed_core_scene(film=film), force_law=law, dt_fraction=dt_fraction, **md)
    state = pair_state(scene, gap=1.02, speed=speed)
    engine = MDEngine(scene, state)
    v_out = np.sqrt(speed**2 - 4.0)
    engine.advance_to(4 * MDModel.of(scene).contact_time + 0.25 / v_out)
    final = engine.state()
    assert np.abs(final.velocities.sum(axis=0)).max() < 1e-12  # pair forces are exactly opposite
    assert final.velocities[:, 1:].max() == 0.0  # head-on stays head-on
    return state.kinetic_energy() - final.kinetic_energy(), final.ruptures, len(final.bridges)


@pytest.mark.slow
def test_thick_shell_outside_forms_the_bridge_at_dc():
    """With the shell outside d_c a thick-film pair closing from beyond d_c is bridged as
    soon as it crosses d_c (the event-driven formation distance), not at d_c - w, and its
    rupture at d_c + w takes dE."""
    scene = md_scene(fixed_core_scene(film="thick", thick_shell="outside"), dt_fraction=120)
    model = MDModel.of(scene)
    speed = 0.5  # closing slowly from r = 1.075
    engine = MDEngine(scene, pair_state(scene, gap=1.075, speed=speed))
    engine.advance_to((1.075 - 1.0695) / speed)
    assert len(engine.state().bridges) == 1  # at r = 1.0695 < d_c: bridged
    fresh = MDEngine(scene, pair_state(scene, gap=1.075, speed=speed))
    fresh.advance_to((1.075 - 1.0705) / speed)
    assert len(fresh.state().bridges) == 0  # at r = 1.0705 > d_c: not yet
    lost = [energy_lost("thick", "shell", v, 240, thick_shell="outside") for v in SPEEDS]
    assert all(r == 1 and b == 0 for _, r, b in lost)
    assert max(abs(e - 1.0) for e, _, _ in lost) < 1e-3
    assert model.rupture_distance == pytest.approx(1.08)


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
@pytest.mark.parametrize("law", LAWS)
def test_rupture_costs_dE_and_error_shrinks_with_dt(film, law):
    """Head-on at six speeds from the threshold to 8.3: each pair ruptures once and loses dE.
    The laws whose force jumps have the work their steps miss at a crossing paid back
    (`wetmd.kernels.forces.jump_kernel`, at the bridge's jumps and at the cores' contact):
    the constant law, whose potential is piecewise quadratic, is then exact to rounding;
    Willett's and Rabinovich's converge as dt^2 (5.9e-4 / 6.3e-4 dE at t_c / 30 in the thin
    film, at the fastest pair; 8e-6 / 1e-5 at t_c / 240). The shell law, smooth but with
    the cores' kink at contact left to the integrator, as dt^2 from t_c / 60."""
    errors = {}
    for fraction in (30, 240):
        out = [energy_lost(film, law, v, fraction) for v in SPEEDS]
        assert all(r == 1 and b == 0 for _, r, b in out), out
        errors[fraction] = np.abs([lost - 1.0 for lost, _, _ in out])
    if law == "constant":
        assert max(errors[30].max(), errors[240].max()) < 1e-10, errors
        return
    coarse, fine = errors[30].max(), errors[240].max()
    assert fine < coarse / 30, (coarse, fine)  # dt^2: 64 for 8 times smaller steps
    assert coarse < (2e-3 if law == "shell" else 1e-3) and fine < (2e-4 if law == "shell" else 2e-5), (coarse, fine)


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
@pytest.mark.parametrize("law, dc", [("shell", 1.01), ("willett", 1.01), ("willett", 1.035), ("rabinovich", 1.01),
                                     ("rabinovich", 1.035)])
def test_the_default_step_resolves_a_short_bridges_steep_force(film, law, dc):
    """The default step at a short bridge, head-on from just beyond d_c at six speeds from
    the threshold to 10: each pair ruptures once and loses dE to 3e-4 dE. Willett's lambda
    and Rabinovich's a fall as (d_c - d)^(3/2) (1.4e-3 / 1.1e-3 d at d_c = 1.01), the
    shell's w as d_c - d, and their error grows as (v dt / length)^2: at t_c / 120 the
    fastest pair lost 1.8e-2 dE too much (Willett, Rabinovich) and the shell's 5.6e-4 at
    d_c = 1.01, where a Willett gas of N = 4096 lost 1.1 dE per particle to the step by
    t0. The default step crosses the length in the law's STEEP_STEPS at the speed 10."""
    scene = fixed_core_scene(film=film, capillary={"rupture_distance": dc}, force_law=law)
    model = MDModel.of(scene)
    assert model.dt < model.contact_time / 120
    errors = []
    for speed in (2.1, 3.0, 4.0, 5.5, 7.5, 10.0):
        state = pair_state(scene, gap=dc + 0.002, speed=speed)
        engine = MDEngine(scene, state)
        engine.advance_to(0.002 / speed + 3 * model.contact_time + (model.rupture_distance - 1.0 + 0.01)
                          / np.sqrt(speed**2 - 4.0))
        final = engine.state()
        assert final.ruptures == 1 and len(final.bridges) == 0
        errors.append(state.kinetic_energy() - final.kinetic_energy() - 1.0)
    assert np.abs(errors).max() < 3e-4, errors


@pytest.mark.parametrize("film", ["thin", "thick"])
@pytest.mark.parametrize("law", LAWS)
def test_bound_pair_stays_bound(film, law):
    """v = 1.5: mu v^2 / 2 = 0.5625 dE < dE. Energy is conserved while bound, to the
    integrator's O(dt^2) (a sample caught mid-way through the thick film's steep 0.01
    shell shows 1.4e-3 dE, the others under 4e-4)."""
    scene = md_scene(fixed_core_scene(film=film), force_law=law, dt_fraction=30)
    state = pair_state(scene, gap=1.01, speed=1.5)
    engine = MDEngine(scene, state)
    deviations = []
    for k in range(1, 11):
        engine.advance_to(0.5 * k)
        obs = engine.observables()
        assert obs["rupture_count"] == 0 and obs["bridge_count"] == 1
        deviations.append(obs["kinetic_energy"] + obs["potential_energy"] - state.kinetic_energy())
    # the laws whose force jumps: their crossings paid back, 1.5e-3 dE at most (Rabinovich's
    # thin film, sampled inside a contact), where they random-walked by 0.03-0.16 dE before
    assert np.abs(deviations).max() < 2e-3


def test_a_slow_crossing_whose_normal_motion_cannot_pay_pays_from_the_tangential():
    """The constant law, thick film (its pull of 50 dE/d from r_f = 1.05 to d_c), the core
    softened 32 times (dt 5.7 times the scene's, as the adaptive core's softest level):
    a bridged pair just inside r_f, leaving at 0.005-0.15 d/tau with 1 d/tau sideways.
    Where the step that crosses r_f owes more work than the pair's normal motion holds, the
    rest comes from its tangential motion: whenever the pair is back inside r_f, E_kin +
    E_pot is E_0 to 1e-6 dE (measured 1.4e-7; 2.1e-3 where the step kept the rest, which
    heated a clustered thick-film gas of this law past the drift check at 1.8 t0)."""
    scene = fixed_core_scene(film="thick", force_law="constant", stiffness=1.25e5 / 32)
    rf = MDModel.of(scene).formation_distance
    assert rf == pytest.approx(1.05)
    c = scene.box_length / 2
    worst, inside = 0.0, 0
    for k, speed in enumerate(np.linspace(0.005, 0.15, 30)):
        r0 = rf - 0.002 * (k % 5 + 1) / 5
        x = np.array([[c - r0 / 2, c, c], [c + r0 / 2, c, c]])
        v = np.array([[-speed / 2, -0.5, 0], [speed / 2, 0.5, 0]])
        state = State(x, v, scene.box_length, bridges=[(0, 1)])
        engine = MDEngine(scene, state)
        for t in np.linspace(0.01, 0.2, 20):
            engine.advance_to(t)
            obs, now = engine.observables(), engine.state()
            if np.linalg.norm(now.positions[1] - now.positions[0]) < rf - 1e-3:
                inside += 1
                worst = max(worst, abs(obs["kinetic_energy"] + obs["potential_energy"] - state.kinetic_energy()))
    assert inside > 300 and worst < 1e-6, (inside, worst)


@pytest.mark.parametrize("law", ["constant", "willett", "rabinovich"])
@pytest.mark.parametrize("softened", [1, 32])
@pytest.mark.parametrize("energy", [0.02, 0.95, 1.05])
def test_a_bonding_pair_is_pressed_by_its_motion_alone_and_escapes_with_dE(law, softened, energy):
    """Thin film, d_c = 1.07, the scene's core and one 32 times softer (the adaptive core's
    softest level): a pair closing head-on with `energy` dE of normal kinetic energy, its
    bridge formed at contact. The bridge pulls nothing while the cores overlap, so the
    cores press together as a dry pair's do, to (2 E / k)^(1/2) (to 1 % at the steps'
    resolution; a pull F_c held below d pressed them to (F_c + (F_c^2 + 2 k E)^(1/2)) / k:
    2.05 times deeper for Willett's 55 dE/d at 0.02 dE), and the bonded pair's least energy
    is at contact, that of hard grains: at 1.05 dE the pair ruptures once and leaves with
    0.05 dE, below dE it stays bound, its energy kept whenever the cores are apart (each
    to 3e-4 dE; the bound pair at 0.02 dE crosses the bridge's jump at contact about 300
    times)."""
    scene = fixed_core_scene(force_law=law, stiffness=1.25e5 / softened)
    model = MDModel.of(scene)
    speed = (4.0 * energy) ** 0.5  # mu v^2 / 2 = E, mu = 1/2
    state = pair_state(scene, gap=1.0005, speed=speed)
    engine = MDEngine(scene, state)
    engine.advance_to(0.0005 / speed + model.contact_time)  # through the first contact, not yet back
    pressed = engine.observables()["max_overlap"]
    assert pressed == pytest.approx((2.0 * energy / model.stiffness) ** 0.5, rel=0.01)
    apart = []  # E_kin + E_pot + E_diss - E whenever the cores are apart (velocity Verlet swings within a contact)
    for t in np.linspace(1.0, 2.0, 201):
        engine.advance_to(t)
        obs, now = engine.observables(), engine.state()
        if np.linalg.norm(now.positions[1] - now.positions[0]) > 1.0:
            apart.append(obs["kinetic_energy"] + obs["potential_energy"] + obs["rupture_count"] - energy)  # dE = 1
    if energy > 1.0:
        assert obs["rupture_count"] == 1 and obs["bridge_count"] == 0
        assert obs["kinetic_energy"] == pytest.approx(energy - 1.0, abs=3e-4)
    else:
        assert obs["rupture_count"] == 0 and obs["bridge_count"] == 1
    assert len(apart) > 10 and np.abs(apart).max() < 3e-4, apart


@pytest.mark.parametrize("speed, film, ruptures", [(10.0, "thick", 1), (10.0, "thin", 0), (4.0, "thick", 0)])
def test_pass_between_d_and_dc(speed, film, ruptures):
    """Closest approach b = 1.03 < r_f = d_c = 1.07 (the thick shell outside d_c): the thick film forms a bridge,
    the thin film never touches. At v = 10 the thick-film pair leaves with mu v_n^2/2 =
    1.84 dE at d_c and loses dE; at v = 4 (0.29 dE) it is captured."""
    scene = md_scene(fixed_core_scene(film=film), force_law="shell", dt_fraction=60, shell_width=0.02)
    state = pair_state(scene, gap=3.0, speed=speed, impact=1.03)
    engine = MDEngine(scene, state)
    engine.advance_to(5.0 / speed)
    final = engine.state()
    lost = state.kinetic_energy() - final.kinetic_energy() - engine.observables()["potential_energy"]
    assert final.ruptures == ruptures
    assert lost == pytest.approx(float(ruptures), abs=2e-3)
    if film == "thin":
        np.testing.assert_array_equal(final.velocities, state.velocities)
    if not ruptures and film == "thick":
        assert final.bridges.tolist() == [[0, 1]]


@pytest.mark.parametrize("core", ["linear", "hertz"])
def test_dry_elastic_collision(core):
    """dE = 0: an elastic head-on collision reverses the relative velocity."""
    scene = md_scene(fixed_core_scene(capillary={"rupture_energy": 0.0}), core=core, dt_fraction=60)
    state = pair_state(scene, gap=1.05, speed=4.0)
    engine = MDEngine(scene, state)
    engine.advance_to(0.06)
    final = engine.state()
    np.testing.assert_allclose(final.velocities[:, 0], [-2.0, 2.0], rtol=2e-4)
    assert final.ruptures == 0 and len(final.bridges) == 0


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_collision_across_the_periodic_face_as_in_the_box(axis):
    """A pair that collides, and ruptures its bridge, across a periodic face while one of
    them crosses it: the list keeps each pair's image from its last build (positions are
    wrapped only then), so the outcome is that of the same pair in the middle of the box
    (to rounding); the read-out positions are in the box, and the images count the
    crossing."""
    scene = md_scene(fixed_core_scene(), dt_fraction=60)
    length = scene.box_length
    e = np.eye(3)[axis]
    drift = -2.0 * e
    centre = pair_state(scene, gap=1.05, speed=4.0, axis=axis)
    # particle 1 starts 0.02 beyond the face and crosses back during the collision
    to_face = (0.02 - centre.positions[1]) * e
    face = State((centre.positions + to_face) % length, centre.velocities + drift, length)
    middle = State(centre.positions, centre.velocities + drift, length)
    finals = []
    for state in (face, middle):
        engine = MDEngine(scene, state)
        engine.advance_to(0.05)
        assert engine.rebuilds == 1  # the first build only: the crossing falls between rebuilds
        final = engine.state()
        assert np.all((final.positions >= 0) & (final.positions < length))
        unwrapped = final.positions + final.images * length
        np.testing.assert_allclose(unwrapped.mean(axis=0), state.positions.mean(axis=0) + drift * engine.time,
                                   rtol=0, atol=1e-9)
        finals.append(final)
    assert finals[0].images[:, axis].tolist() == [0, -1] and not finals[1].images.any()
    assert finals[0].ruptures == finals[1].ruptures == 1
    np.testing.assert_allclose(finals[0].velocities, finals[1].velocities, rtol=0, atol=1e-9)
    separating = np.diff(finals[0].velocities, axis=0)[0][axis]
    assert separating == pytest.approx(np.sqrt(4.0**2 - 4 * scene.rupture_energy), rel=0.02)


@pytest.mark.parametrize("film", ["thin", "thick"])
def test_oblique_rupture_matches_the_event_driven_outcome(film):
    """Impact parameter 0.6, v = 4: the MD's outgoing relative velocity converges to the
    hard-sphere square-well outcome (computed exactly by the event-driven engine, itself
    checked against a hand calculation), and the pair loses dE."""
    from wetmd.ed import EventDrivenEngine

    base = fixed_core_scene(film=film)
    state = pair_state(base, gap=2.0, speed=4.0, impact=0.6)
    reference = EventDrivenEngine(base, state)
    reference.advance_to(1.0)
    expected = np.diff(reference.state().velocities, axis=0)[0]
    scene = md_scene(base, force_law="shell", dt_fraction=60, shell_width=0.01, stiffness=1e6)
    engine = MDEngine(scene, state)
    engine.advance_to(1.0)
    final = engine.state()
    assert final.ruptures == 1
    assert state.kinetic_energy() - final.kinetic_energy() == pytest.approx(1.0, abs=1e-3)
    # soft cores (0.7 % overlap here) and a shell of width 0.01 bend the path slightly
    np.testing.assert_allclose(np.diff(final.velocities, axis=0)[0], expected, atol=0.03 * 4.0)


def test_ruptured_pair_leaves_no_bridge_behind_when_it_flies_free():
    """After a rupture the pair separates beyond the list radius: both particles drop out
    of the force kernel's list, and no stale bridge survives in either bridge buffer."""
    scene = md_scene(fixed_core_scene())
    engine = MDEngine(scene, pair_state(scene, gap=1.3, speed=4.0))
    engine.advance_to(0.085)  # in contact at t = 0.075, bridged, separating
    assert engine.n_active == 2 and engine.observables()["bridge_count"] == 1
    engine.advance_to(1.2)  # ruptured at d_c near t = 0.096, now ~4.9 d apart, lists rebuilt since
    obs = engine.observables()
    assert obs["rupture_count"] == 1 and obs["bridge_count"] == 0 and engine.n_active == 0
    for _ in range(3):  # both buffers, as they alternate
        engine.step_once()
        assert len(engine.state().bridges) == 0
    assert not np.any(engine.forces())


def test_bridge_jumping_out_of_the_list_is_reported():
    """A bridged pair flung apart by 0.6 d in one step leaves the rebuilt list before the
    force kernel sees it rupture: the run stops and says why instead of losing dE."""
    scene = md_scene(fixed_core_scene())
    state = pair_state(scene, gap=1.0, speed=-3000.0, bridged=True)
    engine = MDEngine(scene, state)
    with pytest.raises(SimulationError, match=r"1 bridge\(s\) left the neighbour list unseen"):
        engine.advance_to(engine.dt)


def test_pair_leaving_the_list_right_after_rupture_keeps_no_stale_bridge():
    """Relative speed 0.25 d per step from r = 1.0: ruptured within the list after one
    step (r = 1.25, no rebuild yet), beyond the list radius at the rebuild of the second
    (r = 1.5). The bridge buffer written before the rupture must not come back."""
    scene = md_scene(fixed_core_scene())
    state = pair_state(scene, gap=1.0, speed=-0.25 / MDModel.of(scene).dt, bridged=True)
    engine = MDEngine(scene, state)
    for _ in range(4):
        engine.step_once()
        assert len(engine.state().bridges) == 0
    engine.advance_to(engine.time)  # checks the flags
    assert engine.rupture_count() == 1 and engine.n_active == 0


@pytest.mark.parametrize("factor, offset", [(1.0, 0.01), (1.0 + 1e-9, 0.0)])
@pytest.mark.parametrize("order", list(itertools.permutations(range(3))))
def test_rupture_beside_another_bridge_of_the_same_particle(order, factor, offset):
    """A particle bridged to two others, at rest: one partner beyond the MD's rupture
    distance r_c, at factor r_c + offset (r_c + 0.01: past the margin of the r^2 test;
    (1 + 1e-9) r_c: decided on r), the other overlapping by
    0.02. The first force evaluation ruptures the first bridge and moves its slot out of
    the row's bridged block; the bridged slot that takes its place must still be computed
    in that evaluation. In every labelling (which row holds the pairs, and in what order),
    the remaining pair's force is the core's k delta less the bridge's pull, equal and
    opposite, and the far particle feels nothing."""
    from wetmd.kernels.laws import bridge_force

    scene = fixed_core_scene(n=3)
    model = MDModel.of(scene)
    far = factor * model.rupture_distance + offset
    centre = np.full(3, scene.box_length / 2)
    placed = [centre, centre + [far, 0.0, 0.0], centre + [0.0, 0.98, 0.0]]
    x = np.empty((3, 3))
    for label, position in zip(order, placed):
        x[label] = position
    middle, beyond, near = order
    state = State(x, np.zeros((3, 3)), scene.box_length, bridges=[(middle, beyond), (middle, near)])
    engine = MDEngine(scene, state)
    force = engine.forces()
    after = engine.state()
    assert after.ruptures == 1 and after.bridges.tolist() == [sorted([middle, near])]
    push = model.stiffness * 0.02 - bridge_force(model, 0.98)
    np.testing.assert_allclose(force[near], [0.0, push, 0.0], rtol=1e-12)
    np.testing.assert_allclose(force[middle], [0.0, -push, 0.0], rtol=1e-12)
    assert not force[beyond].any()


@pytest.mark.parametrize("law", ["constant", "willett"])
def test_jump_corrections_are_the_same_in_the_full_list(law):
    """The full list (CUDA's layout: each pair in both rows, listed once by the smaller
    index) pays back the same missed work as the CPU's half list, both films."""
    for film in ("thin", "thick"):
        half = energy_lost(film, law, 6.7, 30, neighbor_list="half")
        full = energy_lost(film, law, 6.7, 30, neighbor_list="full")
        assert full == half and half[1] == 1
