"""MD engine on many particles: conservation laws, bookkeeping, neighbours, error flags."""

import numpy as np
import pytest
from helpers import few_body_scene, md_scene, pair_state

from wetmd.box import Box
from wetmd.errors import SimulationError
from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.md.model import MDModel
from wetmd.scene import Scene
from wetmd.state import State


def dry_gas(n=300, phi=0.1, boundaries="walls-z"):
    return Scene.from_dict({
        "system": {"n_particles": n, "volume_fraction": phi, "boundaries": boundaries},
        "capillary": {"rupture_energy": 0.0},
        "run": {"t_unit": "time"},
    })


def energy_deviations(scene, state, times):
    engine = MDEngine(scene, state)
    e0 = state.kinetic_energy()
    out, overlap = [], 0.0
    for t in times:
        engine.advance_to(t)
        obs = engine.observables()
        out.append((obs["kinetic_energy"] + obs["potential_energy"] - e0) / e0)
        overlap = max(overlap, obs["max_overlap"])
    return np.abs(out), engine, overlap


@pytest.mark.slow
def test_dry_collision_energy_error_shrinks_as_dt_squared():
    """Elastic head-on pairs (dE = 0): the kinetic energy error after the collision,
    averaged over impact speeds, drops by at least 3 per halving of dt (dt^2: 4)."""
    speeds = [2.3, 3.1, 4.4, 5.2, 6.7, 8.3]
    mean_error = []
    for fraction in (30, 60, 120):
        errors = []
        for speed in speeds:
            scene = md_scene(few_body_scene(capillary={"rupture_energy": 0.0}), dt_fraction=fraction)
            state = pair_state(scene, gap=1.02, speed=speed)
            engine = MDEngine(scene, state)
            engine.advance_to(0.03)
            errors.append(abs(engine.state().kinetic_energy() / state.kinetic_energy() - 1))
        mean_error.append(np.mean(errors))
    assert mean_error[0] / mean_error[1] > 3 and mean_error[1] / mean_error[2] > 3, mean_error
    assert mean_error[-1] < 1e-5


def test_dry_gas_conserves_energy_and_momentum():
    scene = dry_gas(boundaries="periodic")
    state = initial_state(scene)
    times = np.linspace(0.02, 0.4, 20)
    coarse, _, _ = energy_deviations(scene.replace(md={"dt": MDModel.of(scene).contact_time / 15}), state, times)
    fine, engine, overlap = energy_deviations(scene.replace(md={"dt": MDModel.of(scene).contact_time / 60}), state, times)
    assert fine.max() < 1e-4
    assert coarse.mean() / fine.mean() > 6  # dt^2 would give 16; chaos makes it noisy
    final = engine.state()
    np.testing.assert_allclose(final.velocities.sum(axis=0), state.velocities.sum(axis=0), atol=1e-9)
    assert overlap > 0.01  # collisions did happen


def test_elastic_walls():
    scene = md_scene(few_body_scene(boundaries="walls-z", capillary={"rupture_energy": 0.0}))
    length = scene.box_length
    x = np.array([[2.0, 2.0, 2.0], [8.0, 8.0, length - 2.0]])
    v = np.array([[0.3, 0.0, -1.0], [0.0, 0.0, 2.0]])
    engine = MDEngine(scene, State(x, v, length))
    engine.advance_to(2.0)
    final = engine.state()
    t = engine.time
    np.testing.assert_allclose(final.positions[:, 2], [0.5 + (t - 1.5), length - 0.5 - 2.0 * (t - 0.75)], rtol=1e-12)
    np.testing.assert_allclose(final.velocities, [[0.3, 0.0, 1.0], [0.0, 0.0, -2.0]], rtol=1e-14)


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_wet_gas_energy_bookkeeping(film):
    """E_kin + E_pot + E_diss stays at E_0 (to 1e-3) while hundreds of bridges rupture, and
    the rupture counter agrees with the bridge table read on the host: every bridge present
    at one sample and gone at the next has ruptured (bridges end no other way), so the
    counter grows by at least that many, and by no more than were present or could form."""
    scene = Scene.from_dict({"system": {"n_particles": 500}, "capillary": {"film": film}})
    state = initial_state(scene)
    engine = MDEngine(scene, state)
    e0 = state.kinetic_energy()
    before, ruptures_before, vanished_total = set(), 0, 0
    for t in np.linspace(0.25, 4.0, 16):
        engine.advance_to(t)
        obs = engine.observables()
        assert abs(obs["kinetic_energy"] + obs["potential_energy"] + obs["dissipated_energy"] - e0) / e0 < 1e-3
        now = set(map(tuple, engine.state().bridges.tolist()))
        vanished = len(before - now)
        assert obs["rupture_count"] - ruptures_before >= vanished
        vanished_total += vanished
        before, ruptures_before = now, obs["rupture_count"]
    assert obs["rupture_count"] > 500 and vanished_total > 50  # the check above saw many bridges go
    assert obs["bridge_count"] == len(before)


@pytest.mark.parametrize("skin, cells", [(0.5, 4), (1.2, 5)])
@pytest.mark.parametrize("layout", ["full", "half"])
@pytest.mark.parametrize("boundaries", ["walls-z", "periodic"])
def test_neighbour_list_matches_brute_force(boundaries, layout, skin, cells, rng):
    """Every pair within the list radius, minimum image, faces and walls included: in both
    rows (full list) or in the row of its smaller slot only (half list). L = 12.8: grid
    cells of twice the list radius (skin 0.5), and of one radius where the box holds
    fewer than three of twice (skin 1.2)."""
    scene = Scene.from_dict({
        "system": {"n_particles": 400, "volume_fraction": 0.1, "boundaries": boundaries},
        "md": {"skin": skin, "neighbor_list": layout},
    })
    state = initial_state(scene)
    length = scene.box_length
    # move a few particles right onto the periodic faces and the walls
    state.positions[:8, 0] = [0.0, 1e-9, length - 1e-9, 0.2, length - 0.2, 0.1, 0.3, length - 0.4]
    state.positions[:8, 2] = np.clip(state.positions[:8, 2], 0.5, length - 0.5)
    state.positions[8:12, 2] = [0.5, 0.5 + 1e-9, length - 0.5, length - 0.6]
    engine = MDEngine(scene, state)
    radius = engine.model.list_radius
    assert engine.model.grid_dim == cells
    box = Box.of(scene)
    dr = box.minimum_image(state.positions[None, :, :] - state.positions[:, None, :])
    close = (np.einsum("ijk,ijk->ij", dr, dr) < radius**2) & ~np.eye(scene.n_particles, dtype=bool)
    neighbors, count, ids = *engine._layer.neighbors.lists(), engine._layer.arrays.particles.ids.numpy()
    slot_of = np.argsort(ids)
    crossing = 0
    for slot in range(scene.n_particles):  # slots hold particles in cell order: ids names them
        i = ids[slot]
        expected = np.flatnonzero(close[i])
        if layout == "half":
            expected = expected[slot_of[expected] > slot]
        assert set(ids[neighbors[slot, : count[slot]]].tolist()) == set(expected.tolist()), i
        crossing += np.any(np.abs(state.positions[close[i], :2] - state.positions[i, :2]) > length / 2)
    assert crossing > 5  # pairs across the periodic faces were tested


def hash_grid_rows(positions, model, half: bool):
    """The rows Warp's own hash grid gives: per slot, the partners' slots within the list
    radius in the order its query meets them (cells of `model.cell_width`)."""
    from wetmd.kernels.md import scalar_type, vector_type

    from wetmd.md.warp_runtime import init_warp

    wp = init_warp()
    T, V = scalar_type(model.precision), vector_type(model.precision)
    n, periodic_z = len(positions), model.periodic_z

    @wp.kernel(enable_backward=False)
    def query(grid: wp.uint64, x: wp.array(dtype=V), rows: wp.array2d(dtype=wp.int32), count: wp.array(dtype=wp.int32),
              radius: T, length: T, half: int):
        i = wp.tid()
        found = int(0)
        j = int(0)
        search = wp.hash_grid_query(grid, x[i], radius)
        while wp.hash_grid_query_next(search, j):
            d = x[j] - x[i]
            for k in range(3):
                if k < 2 or periodic_z:
                    if d[k] >= T(0.5) * length:
                        d[k] = d[k] - length
                    elif d[k] <= T(-0.5) * length:
                        d[k] = d[k] + length
            if j != i and wp.dot(d, d) < radius * radius and (half == 0 or j > i):
                rows[i, found] = j
                found += 1
        count[i] = found

    x = wp.array(positions, dtype=V)
    dim = model.grid_dim
    grid = wp.HashGrid(dim, dim, dim, dtype=T)
    grid.build(x, model.cell_width)
    rows, count = wp.zeros((n, model.max_neighbors), dtype=wp.int32), wp.zeros(n, dtype=wp.int32)
    wp.launch(query, n, inputs=[grid.id, x, rows, count, model.list_radius, model.length, int(half)])
    return rows.numpy(), count.numpy()


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("skin, cells", [(0.5, 4), (1.2, 5)])
@pytest.mark.parametrize("layout", ["full", "half"])
@pytest.mark.parametrize("boundaries", ["walls-z", "periodic"])
def test_neighbour_rows_are_the_hash_grids_slot_for_slot(boundaries, layout, skin, cells, precision):
    """The list's own cell grid walks the cells as Warp's hash grid query does (same cells,
    the same periodic hash, z then y then x, slot order within a cell): each row holds its
    partners in the order the hash grid's query meets them, on faces and walls too (a dry
    gas: no bridge forms to move a slot). Both grids of the test above."""
    scene = Scene.from_dict({
        "system": {"n_particles": 400, "volume_fraction": 0.1, "boundaries": boundaries},
        "capillary": {"rupture_energy": 0.0}, "run": {"t_unit": "time"},
        "md": {"skin": skin, "neighbor_list": layout, "precision": precision},
    })
    state = initial_state(scene)
    length = scene.box_length
    state.positions[:8, 0] = [0.0, 1e-9, length - 1e-9, 0.2, length - 0.2, 0.1, 0.3, length - 0.4]
    state.positions[:8, 2] = np.clip(state.positions[:8, 2], 0.5, length - 0.5)
    engine = MDEngine(scene, state)
    assert engine.model.grid_dim == cells
    lists = engine._layer.neighbors
    neighbors, count = lists.lists()
    expected, expected_count = hash_grid_rows(engine._layer.arrays.particles.x.numpy(), engine.model,
                                              layout == "half")
    np.testing.assert_array_equal(count, expected_count)
    assert count.sum() > 300  # pairs to order: about 2 per row in the half list, 4 in the full
    for slot in range(scene.n_particles):
        np.testing.assert_array_equal(neighbors[slot, :count[slot]], expected[slot, :count[slot]], err_msg=str(slot))


@pytest.mark.slow
def test_spatial_sort_moves_particles_not_physics():
    """Reordering slots by cell renames nothing: the run with and without the sort gives
    the same particles' trajectories (to rounding: only force sums are reordered), the
    same bridges (partners renamed through the reorder) and the same ruptures."""
    data = {"system": {"n_particles": 400, "volume_fraction": 0.1, "temperature": 3.0}, "run": {"t_unit": "time"}}
    scene = Scene.from_dict(data)
    state = initial_state(scene)
    runs = {}
    for sort in (True, False):
        engine = MDEngine(scene.replace(md={"spatial_sort": sort}), state)
        engine.advance_to(1.5)
        engine.synchronize()  # reorders now (otherwise at every tenth list rebuild)
        runs[sort] = engine
    (sorted_run, plain) = runs[True], runs[False]
    ids = sorted_run._layer.arrays.particles.ids.numpy()
    assert not np.array_equal(ids, np.arange(scene.n_particles))  # the sort did move particles
    assert np.array_equal(np.sort(ids), np.arange(scene.n_particles))
    cell = np.floor(sorted_run._layer.arrays.particles.x.numpy() / sorted_run.model.sort_cell_width).astype(np.int64)
    dim = sorted_run.model.sort_grid_dim
    keys = (cell[:, 0] * dim + cell[:, 1]) * dim + cell[:, 2]
    assert np.all(np.diff(keys) >= 0)  # slots in cell order
    ties = np.diff(keys) == 0
    assert ties.sum() > 10 and np.all(np.diff(ids)[ties] > 0)  # same cell: by particle id
    a, b = sorted_run.state(), plain.state()
    assert np.max(np.abs(a.positions - b.positions)) < 1e-8
    assert np.array_equal(a.images, b.images)
    assert len(a.bridges) > 20 and np.array_equal(a.bridges, b.bridges)
    assert a.ruptures == b.ruptures > 0


@pytest.mark.parametrize("film, law, boundaries", [("thin", "well", "walls-z"), ("thin", "shell", "walls-z"),
                                                 ("thick", "willett", "periodic")])
def test_device_resident_blocks_repeat_the_eager_steps_bit_for_bit(film, law, boundaries):
    """The captured graph (rebuild under capture_if, force kernel over N with an early exit,
    reorder copied back) and the eager step with its host reads give the same trajectory,
    bridges, ruptures and rebuild count to the last bit, across several blocks, rebuilds and
    reorders; a step count that is not a multiple of the block ends with eager steps."""
    from wetmd.md.stepper import EAGER_STEPS, GRAPH_STEPS

    scene = Scene.from_dict({"system": {"n_particles": 400, "volume_fraction": 0.05, "boundaries": boundaries},
                             "capillary": {"film": film}, "md": {"force_law": law}})
    scene = md_scene(scene)  # dt = t_c / 30 for every law: the same motion per step, so several rebuilds
    state = initial_state(scene)
    graph, eager = MDEngine(scene, state, graph=True), MDEngine(scene, state, graph=False)
    steps = EAGER_STEPS + 40 * GRAPH_STEPS + 7
    graph.advance_to(steps * graph.dt)
    for _ in range(steps):
        eager.step_once()
    assert graph.steps_taken == eager.steps_taken == steps and graph._layer.stepper.captured is not None and eager._layer.stepper.captured is None
    a, b = graph.state(), eager.state()
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.velocities, b.velocities)
    assert np.array_equal(a.bridges, b.bridges) and a.ruptures == b.ruptures > 10
    assert graph.rebuilds == eager.rebuilds > 20  # several rebuilds, so several reorders (every tenth)
    assert graph.observables() == eager.observables()


def cluster_state(scene, partners):
    """A particle at the box centre touching `partners` others (r = 0.995) on the axes."""
    c = scene.box_length / 2
    directions = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])[:partners]
    x = np.vstack([[c, c, c], c + 0.995 * directions])
    return State(x, np.zeros_like(x), scene.box_length)


def test_bridge_table_overflow_is_reported():
    """The four bridges form in the first step; the table that carries them through a
    rebuild and into the output holds two per particle: the read-out (and the next
    rebuild) says so."""
    scene = md_scene(few_body_scene(n=5, md={"max_bridges": 2}))
    engine = MDEngine(scene, cluster_state(scene, 4))
    engine.advance_to(0.01)
    with pytest.raises(SimulationError, match=r"raise md.max_bridges to at least 4"):
        engine.state()
    rebuilt = MDEngine(scene, cluster_state(scene, 4))
    rebuilt.advance_to(0.01)
    with pytest.raises(SimulationError, match=r"raise md.max_bridges to at least 4"):
        rebuilt.synchronize()
        rebuilt.advance_to(0.02)


def test_initial_bridges_beyond_capacity_are_refused():
    scene = md_scene(few_body_scene(n=5, md={"max_bridges": 2}))
    state = cluster_state(scene, 4)
    state.bridges = np.array([[0, 1], [0, 2], [0, 3]])
    with pytest.raises(ValueError, match=r"more than md.max_bridges = 2"):
        MDEngine(scene, state)


def test_neighbour_overflow_is_reported():
    scene = md_scene(few_body_scene(n=5, md={"max_neighbors": 2}))
    engine = MDEngine(scene, cluster_state(scene, 4))
    with pytest.raises(SimulationError, match=r"raise md.max_neighbors to at least 4"):
        engine.advance_to(0.01)


def test_soft_core_overlap_is_reported():
    """k = 1000, fixed: a head-on pair at v = 15 overlaps by v sqrt(mu / k) = 0.34 d, which
    the run loop's guard refuses at max_overlap = 0.2 and lets pass at 0.4."""
    from wetmd.guards import Guards

    scene = md_scene(few_body_scene(md={"stiffness": 1000.0, "adaptive_stiffness": False}))
    engine = MDEngine(scene, pair_state(scene, gap=1.05, speed=15.0))
    engine.advance_to(0.2)
    obs = {**engine.observables(), "energy_error": 0.0, "energy_drift": 0.0}
    assert obs["max_overlap"] == pytest.approx(15.0 * (0.5 / 1000.0) ** 0.5, rel=0.05)
    with pytest.raises(SimulationError, match=r"cores overlap by 0\.3\d* d at t = 0\.\d+.*md.max_overlap = 0\.2.*"
                                              r"lower md.dt or raise md.stiffness"):
        Guards.of(scene, "md").check(obs, engine, "0.25 t0")
    Guards.of(scene.replace(md={"max_overlap": 0.4}), "md").check(obs, engine, "0.25 t0")


def test_restitution_below_one_is_refused():
    scene = few_body_scene(contact={"restitution": 0.9})
    with pytest.raises(ValueError, match=r"contact.restitution = 0.9: the MD engine has elastic cores only"):
        MDEngine(scene, pair_state(scene, gap=1.5, speed=1.0))


@pytest.mark.slow
def test_float32_follows_float64_on_a_short_run():
    """From one state, float32 and float64 follow the same trajectory until chaos amplifies
    the rounding: at t = 0.25 (about 1200 steps, 68 ruptures) positions agree to 0.05 d (measured
    8e-3), the rupture counts exactly, T to 1e-4; they do differ (float32 really is float32),
    and each keeps its energy books."""
    scene = Scene.from_dict({"system": {"n_particles": 300}})
    state = initial_state(scene)
    runs = {}
    for precision in ("float64", "float32"):
        engine = MDEngine(scene.replace(md={"precision": precision}), state)
        engine.advance_to(0.25)
        obs = engine.observables()
        e0 = state.kinetic_energy()
        assert abs(obs["kinetic_energy"] + obs["potential_energy"] + obs["dissipated_energy"] - e0) / e0 < 2e-3
        runs[precision] = engine.state()
    a, b = runs["float64"], runs["float32"]
    assert b.positions.dtype == np.float64  # read-outs are float64 whatever the precision
    gap = np.abs(a.positions - b.positions)
    gap = np.minimum(gap, a.box_length - gap)
    assert 1e-9 < gap.max() < 0.05
    assert a.ruptures == b.ruptures > 20
    assert b.temperature() == pytest.approx(a.temperature(), rel=1e-4)


def test_missing_device_is_a_clear_error():
    scene = md_scene(few_body_scene(md={"device": "cuda:7"}))
    with pytest.raises(ValueError, match=r"md.device = 'cuda:7': not available on this machine; Warp found \['cpu'"):
        MDEngine(scene, pair_state(scene, gap=1.5, speed=1.0))



@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_half_and_full_lists_give_the_same_gas(film):
    """The CPU's half list computes each pair once and applies it to both particles; the
    full list (CUDA's) computes it twice. In a dense gas with clusters (many-body
    contacts, so the force sums are reordered) both give the same bridges, ruptures and
    rebuilds, and positions equal to rounding."""
    scene = Scene.from_dict({"system": {"n_particles": 400, "volume_fraction": 0.1, "temperature": 3.0},
                             "capillary": {"film": film}, "run": {"t_unit": "time"}})
    state = initial_state(scene)
    runs = {}
    for layout in ("half", "full"):
        engine = MDEngine(scene.replace(md={"neighbor_list": layout}), state)
        assert engine.model.half_list == (layout == "half")
        engine.advance_to(1.0)
        runs[layout] = engine
    a, b = runs["half"].state(), runs["full"].state()
    assert np.max(np.abs(a.positions - b.positions)) < 1e-9
    assert np.array_equal(a.bridges, b.bridges) and len(a.bridges) > 50
    assert a.ruptures == b.ruptures > 10 and runs["half"].rebuilds == runs["full"].rebuilds
    oa, ob = runs["half"].observables(), runs["full"].observables()
    assert oa["potential_energy"] == pytest.approx(ob["potential_energy"], rel=1e-9, abs=1e-9)
    assert oa["bridge_count"] == ob["bridge_count"] and oa["max_overlap"] == pytest.approx(ob["max_overlap"], rel=1e-9)
