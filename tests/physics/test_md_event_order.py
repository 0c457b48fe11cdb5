"""The well law in few bodies: a step's events at d_c in time order, by outcomes.

Each case is worked out by hand from the event-driven model (docs/model.md): a bridged
pair reaching d_c with normal relative speed u ruptures if mu u^2 / 2 > dE (mu = 1/2,
dE = 1: u > 2), leaving at (u^2 - 4)^(1/2), and is otherwise reflected; equal masses
share each change of the relative velocity half and half. The particles fly freely
between events (no core is touched), so the MD must give the event-driven engine's
positions and velocities to rounding, which bridges survive included, whatever the
particles' numbering and the order in which the step listed its events. Each case puts
two or more events of one particle into one MD step, at times the step must order.
"""

import numpy as np
import pytest
from helpers import cluster_scene, few_body_scene

from wetmd.ed.engine import EventDrivenEngine
from wetmd.md import MDEngine
from wetmd.state import State

DC = 1.07
STEP = 3
"""The events fall into the MD's step STEP (counted from 0)."""


def well_scene(n, film="thin"):
    return few_body_scene(n=n, film=film, md={"force_law": "well"})


def md_step(scene, velocities) -> float:
    """The MD's step [time] for a state with these speeds along x (the adaptive core's level
    follows the temperature)."""
    length = scene.box_length
    probe = np.arange(len(velocities))[:, None] * np.array([2.0, 0.0, 0.0]) + length / 4
    return MDEngine(scene, State(probe, np.outer(velocities, [1.0, 0.0, 0.0]), length)).dt


def line_state(scene, offsets, velocities, bridges):
    """Particles on the x axis through the box centre at `offsets` [d], velocities along x."""
    centre = np.full(3, scene.box_length / 2)
    x = centre + np.outer(offsets, [1.0, 0.0, 0.0])
    v = np.outer(velocities, [1.0, 0.0, 0.0])
    return State(x, v, scene.box_length, bridges=bridges)


def both_engines(scene, state, steps):
    """(MD state, event-driven state) after `steps` MD steps, at the MD's time."""
    md = MDEngine(scene, state)
    md.advance_to(steps * md.dt)
    ed = EventDrivenEngine(scene, state)
    ed.advance_to(md.time)
    return md.state(), ed.state()


def assert_same_outcome(md, ed):
    """Positions and velocities to 1e-9, the same bridges, the same ruptures."""
    np.testing.assert_allclose(md.velocities, ed.velocities, rtol=0, atol=1e-9)
    np.testing.assert_allclose(md.positions, ed.positions, rtol=0, atol=1e-9)
    assert md.bridges.tolist() == ed.bridges.tolist()
    assert md.ruptures == ed.ruptures


def two_leaving(scene, first, second, u=1.5):
    """Particle 0 at rest between 1 (at -x) and 2 (at +x), bridged to both, each leaving
    at u; pair (0, 1) reaches d_c at `first` of step STEP, (0, 2) at `second` (fractions)."""
    dt = md_step(scene, [0.0, -u, u])
    reach1, reach2 = (STEP + first) * dt, (STEP + second) * dt
    return line_state(scene, [0.0, -(DC - u * reach1), DC - u * reach2], [0.0, -u, u], [(0, 1), (0, 2)])


@pytest.mark.parametrize("film", ["thin", "thick"])
@pytest.mark.parametrize("first, second, survivor, signs", [
    (0.8, 0.3, [0, 2], (+1, -1, 0)),   # (0, 2) first: reflected, 0 takes +u; then (0, 1) leaves at 2u
    (0.3, 0.8, [0, 1], (-1, 0, +1)),   # (0, 1) first
])
def test_two_events_of_one_particle_in_one_step_in_time_order(film, first, second, survivor, signs):
    """u = 1.5 (each pair alone stays bound: 0.5625 dE). The earlier pair is reflected: 0
    takes the partner's velocity, the partner stops; the later pair then leaves at 2u = 3
    (2.25 dE) and ruptures at 5^(1/2): 0 and the later partner end at -+5^(1/2) / 2, the
    earlier partner at rest, its bridge left. Applied in the list's order (the later pair
    first, whichever it is) the other bridge would break."""
    scene = well_scene(3, film)
    md, ed = both_engines(scene, two_leaving(scene, first, second), STEP + 2)
    half_root5 = np.sqrt(5.0) / 2
    np.testing.assert_allclose(md.velocities[:, 0], np.array(signs) * half_root5, rtol=0, atol=1e-12)
    assert md.bridges.tolist() == [survivor] and md.ruptures == 1
    assert md.kinetic_energy() + 1.0 == pytest.approx(2.25, abs=1e-12)
    assert_same_outcome(md, ed)


@pytest.mark.parametrize("order", [[0, 1, 2], [2, 0, 1], [1, 2, 0], [2, 1, 0]])
def test_the_outcome_does_not_depend_on_the_numbering(order):
    """The same three bodies numbered four ways: the same velocities and surviving bridge,
    particle for particle."""
    scene = well_scene(3)
    state = two_leaving(scene, 0.8, 0.3)
    rename = np.argsort(order)  # old id -> new id
    renamed = State(state.positions[order], state.velocities[order], state.box_length,
                    bridges=[tuple(sorted((rename[i], rename[j]))) for i, j in state.bridges])
    md = MDEngine(scene, renamed)
    md.advance_to((STEP + 2) * md.dt)
    final = md.state()
    reference = MDEngine(scene, state)
    reference.advance_to(md.time)
    expected = reference.state()
    np.testing.assert_allclose(final.velocities, expected.velocities[order], rtol=0, atol=1e-12)
    np.testing.assert_allclose(final.positions, expected.positions[order], rtol=0, atol=1e-12)
    assert sorted(tuple(sorted(order[k] for k in pair)) for pair in final.bridges.tolist()) == [(0, 2)]


def cascade(scene, u, times):
    """Bodies 3 - 2 - 0 - 1 on the x axis, bridged in a chain, 1 leaving 0 at u, the others
    at rest: (0, 1) reaches d_c at times[0] of step STEP; each pair further down the chain
    is placed where the one before, if reflected with 0 taking u, sends it to d_c at the
    next of `times` (fractions of the step)."""
    dt = md_step(scene, [0.0, u, 0.0, 0.0])
    t = (STEP + np.asarray(times)) * dt
    x1 = DC - u * t[0]
    x2 = -(DC - u * (t[1] - t[0]))
    x3 = x2 - (DC - u * (t[2] - t[1]))
    return line_state(scene, [0.0, x1, x2, x3], [0.0, u, 0.0, 0.0], [(0, 1), (0, 2), (2, 3)])


@pytest.mark.parametrize("film", ["thin", "thick"])
def test_an_event_sends_the_next_pair_to_dc_in_the_same_step(film):
    """u = 1.5: (0, 1) is reflected at 0.1 of the step (0 takes u, 1 stops), which sends
    (0, 2) to d_c at 0.4 (reflected: 2 takes u, 0 stops), which sends (2, 3) to d_c at 0.7
    (3 takes u). Pairs (0, 2) and (2, 3) are at rest at the step's start: only the first
    event brings them to d_c in this step. Every bridge holds; 3 ends moving at u."""
    scene = well_scene(4, film)
    md, ed = both_engines(scene, cascade(scene, 1.5, [0.1, 0.4, 0.7]), STEP + 1)
    np.testing.assert_allclose(md.velocities[:, 0], [0.0, 0.0, 0.0, 1.5], rtol=0, atol=1e-12)
    assert md.bridges.tolist() == [[0, 1], [0, 2], [2, 3]] and md.ruptures == 0
    assert_same_outcome(md, ed)


@pytest.mark.parametrize("film", ["thin", "thick"])
def test_a_rupture_sends_the_next_pair_to_dc_in_the_same_step(film):
    """u = 3: (0, 1) ruptures at 0.1 of the step, leaving at 5^(1/2): 0 takes (3 - 5^(1/2)) /
    2 = 0.382, 1 keeps 3 - 0.382; pair (0, 2), placed for a partner leaving at u, now
    separates at 0.382 only and still reaches d_c in the step; reflected, 2 takes 0.382."""
    scene = well_scene(4, film)
    state = cascade(scene, 3.0, [0.1, 0.15, 0.9])
    md, ed = both_engines(scene, state, STEP + 1)
    kick = (3.0 - np.sqrt(5.0)) / 2
    np.testing.assert_allclose(md.velocities[:, 0], [0.0, 3.0 - kick, kick, 0.0], rtol=0, atol=1e-12)
    assert md.bridges.tolist() == [[0, 2], [2, 3]] and md.ruptures == 1
    assert_same_outcome(md, ed)


class PermutedListing:
    """The recorded launches that list a step's candidates, followed by a random permutation
    of the list (each pair's own order kept), as CUDA's threads might have filled it."""

    def __init__(self, engine, seed):
        self.engine, self.listing = engine, engine._layer.stepper.well_launches[0]
        self.rng = np.random.default_rng(seed)
        self.largest = 0

    def launch(self):
        for launch in self.listing:
            launch.launch()
        w = self.engine._layer.arrays.well
        count = int(w.pairs.count.numpy()[0])
        self.largest = max(self.largest, count)
        order = self.rng.permutation(count)
        for array in (w.pairs.i, w.pairs.j, w.start):
            values = array.numpy()
            values[:count] = values[:count][order]
            array.assign(values)


def test_a_permuted_event_list_gives_bit_identical_states():
    """A hot bridged fcc cluster (T about 2 dE, every pair at 1.068 d, just inside d_c):
    up to 39 pairs listed at a step's start and about a hundred more in its closure,
    particles with several events in one step. Twenty steps with each step's list shuffled
    give the same positions, velocities and bridges, bit for bit, as with the list as
    filled."""
    scene, state = cluster_scene(2.2, 1.068, 150.0, seed=3, force_law="well")
    runs = []
    for seed in (None, 1, 2):
        engine = MDEngine(scene, state, graph=False)
        if seed is not None:
            shuffled = PermutedListing(engine, seed)
            engine._layer.stepper.well_launches = ([shuffled], *engine._layer.stepper.well_launches[1:])
        for _ in range(20):
            engine.step_once()
        runs.append(engine.state())
        if seed is not None:
            assert shuffled.largest > 30  # a list worth shuffling
    assert runs[0].ruptures > 0
    for other in runs[1:]:
        assert np.array_equal(other.positions, runs[0].positions)
        assert np.array_equal(other.velocities, runs[0].velocities)
        assert other.bridges.tolist() == runs[0].bridges.tolist()
