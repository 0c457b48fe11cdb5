"""Cluster analysis on structures with known answers, built here."""

import numpy as np
import pytest

from wetmd.analysis import Clusters, energy_partition, fractal_dimension
from wetmd.analysis.structure import box_counting, partial_clusters, two_regime_fit
from wetmd.box import Box
from wetmd.state import State

L = 40.0


def structure(points, bonds, velocities=None, box=None):
    box = box or Box(L, periodic_z=True)
    points = np.asarray(points, dtype=float)
    v = np.zeros_like(points) if velocities is None else np.asarray(velocities, dtype=float)
    positions, _ = box.wrap(points)
    return box, State(positions, v, box.length, bridges=bonds)


def chain(m, start=(5.0, 5.0, 5.0), spacing=1.0, axis=0):
    pts = np.array(start) + np.outer(np.arange(m), np.eye(3)[axis]) * spacing
    return pts, [(k, k + 1) for k in range(m - 1)]


def lattice_bonds(points, reach=1.01):
    from scipy.spatial import cKDTree

    return cKDTree(points).query_pairs(reach, output_type="ndarray")


def test_chain_has_dimension_one():
    masses, radii = [], []
    for m in (4, 8, 16, 32):
        box, state = structure(*chain(m))
        c = Clusters(box, 1.0).compute(state)
        masses.append(m)
        radii.append(c.radius_of_gyration()[0])
        # r_g of m equally spaced points: sqrt((m^2 - 1) / 12)
        assert radii[-1] == pytest.approx(np.sqrt((m * m - 1) / 12), rel=1e-12)
    assert fractal_dimension(masses, radii, min_mass=3, min_per_bin=1) == pytest.approx(1.0, abs=0.1)


def test_compact_ball_has_dimension_three():
    masses, radii = [], []
    grid = np.array(np.meshgrid(*[np.arange(12)] * 3, indexing="ij")).reshape(3, -1).T.astype(float)
    for radius in (2.0, 3.0, 4.0, 5.5):
        pts = grid[np.linalg.norm(grid - 5.5, axis=1) <= radius] + 10.0
        box, state = structure(pts, lattice_bonds(pts))
        c = Clusters(box, 1.0).compute(state)
        assert c.count == 1
        masses.append(len(pts))
        radii.append(c.radius_of_gyration()[0])
    assert fractal_dimension(masses, radii, min_mass=3, min_per_bin=1) == pytest.approx(3.0, abs=0.25)


def test_flat_sheet_box_counting_dimension_two():
    g = np.arange(32, dtype=float)
    sheet = np.array(np.meshgrid(g, g, indexing="ij")).reshape(2, -1).T
    pts = np.column_stack([sheet, np.full(len(sheet), 7.3)]) + 0.5
    sizes, counts = box_counting(pts, 32.0, sizes=32.0 / np.array([1, 2, 4, 8, 16, 32]))
    slope = np.polyfit(np.log(sizes), np.log(counts), 1)[0]
    assert -slope == pytest.approx(2.0, abs=1e-9)
    fit = two_regime_fit(sizes, counts)
    assert -fit.slope_small == pytest.approx(2.0, abs=1e-6) and -fit.slope_large == pytest.approx(2.0, abs=1e-6)


def test_two_regime_fit_finds_the_crossover():
    x = np.geomspace(1, 100, 30)
    y = np.where(x < 10, x**2, 100 * (x / 10) ** 3)
    fit = two_regime_fit(x, y)
    assert fit.slope_small == pytest.approx(2, abs=0.05) and fit.slope_large == pytest.approx(3, abs=0.05)
    assert fit.crossover == pytest.approx(10, rel=0.2)
    assert fit(x) == pytest.approx(y, rel=0.1)  # the broken line the figure draws


def test_a_single_line_fit_passes_through_its_points():
    """Too few points for two regimes: one power law y = 3 x^2, both slopes 2, exact at every x."""
    x = np.array([1.0, 2.0, 4.0, 8.0])
    fit = two_regime_fit(x, 3 * x**2)
    assert fit.slope_small == pytest.approx(2) and fit.slope_large == pytest.approx(2)
    assert fit(x) == pytest.approx(3 * x**2)


def rigid_rotation(points, omega):
    centre = points.mean(axis=0)
    return np.cross(omega, points - centre)


@pytest.mark.parametrize("points, f_rot, f_int", [
    ([[5.0, 5, 5], [6.0, 5, 5]], 2, 1),  # dimer: the bond's stretch
    ([[5.0, 5, 5], [6.0, 5, 5], [5.5, 5 + np.sqrt(3) / 2, 5]], 3, 3),  # triangle
    ([[5.0, 5, 5], [6.0, 5, 5], [7.0, 5, 5]], 2, 4),  # straight trimer: no spin about its axis
])
def test_rigid_rotation_is_all_rotational(points, f_rot, f_int):
    points = np.array(points)
    v = rigid_rotation(points, np.array([0.0, 0.3, 0.4]))
    bonds = lattice_bonds(points)
    box, state = structure(points, bonds, v)
    c = Clusters(box, 10.0).compute(state)
    p = energy_partition(c)
    assert p.f_rot == f_rot and p.f_int == f_int
    assert p.E_rot == pytest.approx(state.kinetic_energy(), rel=1e-10)
    assert abs(p.E_int) < 1e-12 and p.E_tr == pytest.approx(0.0, abs=1e-14)


def test_translating_cluster_and_singles():
    pts, bonds = chain(5)
    v = np.tile([0.2, -0.1, 0.3], (5, 1))
    single = np.array([[20.0, 20, 20]])
    box, state = structure(np.vstack([pts, single]), bonds, np.vstack([v, [[1.0, 0, 0]]]))
    p = energy_partition(Clusters(box, 1.0).compute(state))
    assert p.E_tr == pytest.approx(state.kinetic_energy(), rel=1e-12)
    assert abs(p.E_rot) < 1e-12 and abs(p.E_int) < 1e-12
    assert p.f_tr == 6 and p.T_tr == pytest.approx(2 * state.kinetic_energy() / 6)


def test_partition_of_a_mass_class_is_that_of_its_clusters_alone():
    """A spinning triangle, a translating dimer and a single: the partition of each mass
    class is computed by hand, and the classes add up to the whole."""
    from wetmd.analysis.partition import cluster_energies

    triangle = np.array([[5.0, 5, 5], [6.0, 5, 5], [5.5, 5 + np.sqrt(3) / 2, 5]])
    dimer = np.array([[20.0, 20, 20], [21.0, 20, 20]])
    single = np.array([[30.0, 10, 10]])
    v = np.vstack([rigid_rotation(triangle, np.array([0.0, 0.0, 0.5])), np.tile([0.0, 0.2, 0.0], (2, 1)),
                   [[0.0, 0.0, 0.6]]])
    box, state = structure(np.vstack([triangle, dimer, single]), [(0, 1), (1, 2), (0, 2), (3, 4)], v)
    energies = cluster_energies(Clusters(box, 10.0).compute(state))
    assert sorted(energies.masses) == [1, 2, 3]
    # the triangle: I_z = 3 * (1 / sqrt(3))^2 = 1 about its centre, E_rot = I_z w^2 / 2
    spinning = energies.partition(energies.masses == 3)
    assert spinning.E_rot == pytest.approx(0.5 * 1.0 * 0.5**2, rel=1e-12) and spinning.f_rot == 3
    assert spinning.T_rot == pytest.approx(2 * 0.125 / 3, rel=1e-12) and abs(spinning.E_tr) < 1e-14
    moving = energies.partition(energies.masses == 2)
    assert moving.T_tr == pytest.approx(2 * 0.2**2 / 3, rel=1e-12) and moving.f_rot == 2 and moving.f_int == 1
    alone = energies.partition(energies.masses == 1)
    assert alone.T_tr == pytest.approx(0.6**2 / 3, rel=1e-12) and alone.f_rot == 0 and np.isnan(alone.T_rot)
    whole = energies.partition()
    assert whole.E_tr + whole.E_rot + whole.E_int == pytest.approx(state.kinetic_energy(), rel=1e-12)
    assert whole.E_rot == pytest.approx(spinning.E_rot + moving.E_rot + alone.E_rot, rel=1e-12)
    assert whole.f_tr == 9 and whole.f_rot == 5


def test_cluster_cut_by_the_faces_has_the_same_radius_of_gyration(rng):
    # a random walk cluster, placed in the middle and across the corner of the box
    steps = rng.normal(size=(30, 3))
    steps /= np.linalg.norm(steps, axis=1)[:, None]
    walk = np.cumsum(steps, axis=0)
    bonds = [(k, k + 1) for k in range(29)]
    box, inside = structure(walk + 20.0, bonds)
    _, across = structure(walk - walk.mean(axis=0), bonds)  # centred on the corner: cut by every face
    rg_inside = Clusters(box, 1.0).compute(inside).radius_of_gyration()
    c = Clusters(box, 1.0).compute(across)
    assert (np.abs(across.positions - across.positions.mean(axis=0)) > 10).any()  # really cut
    assert c.count == 1
    assert c.radius_of_gyration()[0] == pytest.approx(rg_inside[0], rel=1e-12)
    assert not c.percolating.any()


def test_percolation_for_a_chain_that_wraps():
    m = int(L)
    wrapping, bonds = chain(m)
    bonds = bonds + [(m - 1, 0)]  # the last particle bonds to the first through the face
    box, state = structure(wrapping, bonds)
    c = Clusters(box, 1.0).compute(state)
    assert c.percolating.tolist() == [True] and c.spanning_axes[0].tolist() == [True, False, False]
    assert c.reaches_across.tolist() == [True]
    open_chain, open_bonds = chain(m - 3)
    box, state = structure(open_chain, open_bonds)
    c = Clusters(box, 1.0).compute(state)
    assert not c.percolating.any() and not c.reaches_across.any()
    # L particles in a row, the loop left open: the spheres cover the width, no wrap-around
    box, state = structure(*chain(m))
    c = Clusters(box, 1.0).compute(state)
    assert not c.percolating.any() and c.reaches_across.tolist() == [True]
    box, state = structure(*chain(m - 1))
    assert not Clusters(box, 1.0).compute(state).reaches_across.any()


def test_a_cluster_joins_the_walls_when_its_spheres_touch_both():
    """With walls in z a chain of L spheres from z = d/2 touches both walls (centre extent
    L - d); one sphere fewer, or the same chain in a periodic box, does not."""
    m = int(L)
    walls = Box(L, periodic_z=False)
    pts, bonds = chain(m, start=(5.0, 5.0, 0.5), axis=2)
    c = Clusters(walls, 1.0).compute(structure(pts, bonds, box=walls)[1])
    assert c.joins_walls.tolist() == [True] and not c.reaches_across.any()
    pts, bonds = chain(m - 1, start=(5.0, 5.0, 0.5), axis=2)
    assert not Clusters(walls, 1.0).compute(structure(pts, bonds, box=walls)[1]).joins_walls.any()
    periodic = Box(L, periodic_z=True)
    pts, bonds = chain(m, start=(5.0, 5.0, 0.5), axis=2)
    assert not Clusters(periodic, 1.0).compute(structure(pts, bonds, box=periodic)[1]).joins_walls.any()


def test_walls_axis_never_percolates():
    m = int(L)
    pts, bonds = chain(m, axis=2)
    box, state = structure(pts, bonds + [(m - 1, 0)], box=Box(L, periodic_z=False))
    c = Clusters(box, 1.0).compute(state)
    assert not c.percolating.any() and not c.reaches_across.any()


def test_sizes_and_mean_mass():
    """Clusters of masses 1, 2 and 5 (a monomer, a dimer, a pentamer chain) far apart:
    n_m = 1 at m = 1, 2, 5, and the mass-weighted mean mass (1 + 4 + 25) / 8 = 3.75."""
    monomer, _ = chain(1, start=(2.0, 2.0, 2.0))
    dimer, dimer_bonds = chain(2, start=(2.0, 12.0, 2.0))
    pentamer, pentamer_bonds = chain(5, start=(2.0, 2.0, 12.0))
    points = np.vstack([monomer, dimer, pentamer])
    bonds = [(a + 1, b + 1) for a, b in dimer_bonds] + [(a + 3, b + 3) for a, b in pentamer_bonds]
    box, state = structure(points, bonds)
    c = Clusters(box, 1.0).compute(state)
    assert c.size_distribution.tolist() == [0, 1, 1, 0, 0, 1]
    assert c.mean_mass == pytest.approx(3.75, rel=1e-15)


def test_fast_pair_is_not_a_neighbour():
    pts = np.array([[5.0, 5, 5], [6.0, 5, 5]])
    # mu |dv|^2 / 2 = |dv|^2 / 4: 1.21 dE > dE (dv = 2.2) versus 0.81 dE (dv = 1.8)
    for dv, count in ((2.2, 2), (1.8, 1)):
        box, state = structure(pts, [(0, 1)], [[0, 0, 0], [0, dv, 0]])
        assert Clusters(box, 1.0).compute(state).count == count


def test_reading_before_compute_is_an_error():
    with pytest.raises(RuntimeError, match=r"call compute\(state\) before"):
        _ = Clusters(Box(L), 1.0).labels


def test_partial_clusters_of_a_chain_grow_linearly(rng):
    box, state = structure(*chain(41))
    c = Clusters(box, 1.0).compute(state)
    mass, radius = partial_clusters(c, 0, starts=10, rng=rng)
    assert mass[0] == 1 and radius[0] == 0
    assert np.all(np.diff(mass) > 0)


def test_partial_clusters_follow_the_bonds_around_the_box(rng):
    """A closed ring of 40 particles wrapping around the box (L = 40): from every seed the
    partial cluster of i bond steps is a straight line of 2i + 1 particles, r_g =
    ((2i + 1)^2 - 1)^(1/2) / 12^(1/2), up to the half ring; it does not fold back at the
    box's faces (each partial cluster is unwrapped from its own seed)."""
    m = int(L)
    ring, bonds = chain(m)
    box, state = structure(ring, bonds + [(m - 1, 0)])
    c = Clusters(box, 1.0).compute(state)
    assert c.percolating[0]
    mass, radius = partial_clusters(c, 0, starts=m, rng=rng)
    shells = np.arange(m // 2)
    np.testing.assert_allclose(mass[: m // 2], 2 * shells + 1)
    np.testing.assert_allclose(radius[: m // 2], np.sqrt(((2 * shells + 1) ** 2 - 1) / 12), rtol=1e-12)


def test_partition_counts_every_cluster_the_percolating_one_too():
    """A chain of m = L particles that wraps around the box, drifting at (0.1, 0.2, 0), beside
    a translating dimer. The paper's partition divides all 3N degrees of freedom: the ring
    translates (3) and cannot rotate (0 rotational, 3 m - 3 internal), the dimer 3 / 2 / 1;
    every motion here is translation, so T_tr = 2 E_kin / 6 and T_int = 0. The former
    variant, percolating clusters left out, is the dimer's alone; with no cluster left it
    has no temperatures at all (NaN)."""
    m = int(L)
    ring, ring_bonds = chain(m)
    ring_bonds = ring_bonds + [(m - 1, 0)]
    dimer = np.array([[20.0, 20.0, 20.0], [21.0, 20.0, 20.0]])
    points = np.vstack([ring, dimer])
    v = np.vstack([np.tile([0.1, 0.2, 0.0], (m, 1)), np.tile([0.3, 0.0, 0.1], (2, 1))])
    box, state = structure(points, ring_bonds + [(m, m + 1)], v)
    clusters = Clusters(box, 10.0).compute(state)
    assert clusters.percolating.sum() == 1
    p = energy_partition(clusters)
    assert p.f_tr == 6 and p.f_rot == 2 and p.f_int == (3 * m - 3) + 1
    assert p.f_tr + p.f_rot + p.f_int == 3 * (m + 2)  # all 3N
    ring_energy, dimer_energy = 0.5 * m * (0.1**2 + 0.2**2), 0.5 * 2 * (0.3**2 + 0.1**2)
    assert p.E_tr == pytest.approx(ring_energy + dimer_energy, rel=1e-12)
    assert p.T_tr == pytest.approx(2 * (ring_energy + dimer_energy) / 6, rel=1e-12)
    assert abs(p.E_rot) < 1e-12 and abs(p.E_int) < 1e-12
    former = energy_partition(clusters, include_percolating=False)
    assert former.f_tr == 3 and former.f_rot == 2 and former.f_int == 1
    assert former.E_tr == pytest.approx(dimer_energy, rel=1e-12)
    ring_only = Clusters(box, 10.0).compute(structure(ring, ring_bonds, v[:m])[1])
    assert np.isnan(energy_partition(ring_only, include_percolating=False).T_tr)  # not 0.0
    assert energy_partition(ring_only).T_tr == pytest.approx(2 * ring_energy / 3, rel=1e-12)


def test_box_counting_is_fitted_between_its_saturations():
    """Sheets of spacing d stacked every 8 d fill a box of 64 d: sheet-like (D = 2) below
    8 d, every box full (D = 3) above. Below d every centre has its own box; the two-regime
    fit over all sizes (the former method) reports D well below 2 at small l; between the
    saturations the fit finds 2, 3 and the crossover at 8 d, with the window it used."""
    from wetmd.analysis.structure import box_counting_fit

    g = np.arange(64, dtype=float)
    sheet = np.array(np.meshgrid(g, g, indexing="ij")).reshape(2, -1).T
    pts = np.vstack([np.column_stack([sheet, np.full(len(sheet), z)]) for z in np.arange(0, 64, 8.0)]) + 0.25
    sizes, counts = box_counting(pts, 64.0)
    assert sizes.min() < 1.0 and counts.max() == len(pts)
    assert -two_regime_fit(sizes, counts).slope_small < 1.7  # the lower saturation pulls it down
    fit, window = box_counting_fit(sizes, counts, len(pts), 64.0)
    assert -fit.slope_small == pytest.approx(2.0, abs=0.1) and -fit.slope_large == pytest.approx(3.0, abs=0.1)
    assert fit.crossover == pytest.approx(8.0, rel=0.3)
    assert 1.0 <= window[0] < 2.0 and 16.0 <= window[1] <= 32.0


def test_fast_rotating_bridged_pair_is_counted_as_left_out():
    """Bridged dimers with dE = 1: one spinning (relative speed 2.4 across the bond, kinetic
    energy mu v^2 / 2 = 1.44 dE, radial 0): not a cluster bond by the paper's criterion,
    counted as a bound pair left out; one separating at 2.4 (radial 1.44 dE): not bound."""
    pts = np.array([[5.0, 5, 5], [6.0, 5, 5], [10.0, 5, 5], [11.0, 5, 5]])
    v = np.array([[0, -1.2, 0], [0, 1.2, 0], [-1.2, 0, 0], [1.2, 0, 0]])
    box, state = structure(pts, [(0, 1), (2, 3)], v)
    c = Clusters(box, 1.0).compute(state)
    assert c.count == 4 and c.bound_left_out == 1
    slow = Clusters(box, 2.0).compute(state)  # with dE = 2 both are bonds
    assert slow.count == 2 and slow.bound_left_out == 0


def test_fractal_trend_fits_each_half_t0_window_on_its_own(rng):
    """Clusters with r_g = m^(1/2) for t < 1.5 t0 and m^(1/3) after: the windows of 0.5 t0
    give D_f = 2, 3 and 3, each from its own snapshots, the last ending at the last snapshot,
    not past it; a window of a few clusters gives None."""
    from wetmd.analysis.clusters import PooledFractal

    t0 = 100.0
    times = [100.0, 125.0, 150.0, 175.0, 200.0, 225.0]
    masses = [rng.integers(10, 2000, 300).astype(float) for _ in times]
    radii = [m ** (0.5 if t < 150.0 else 1 / 3) for m, t in zip(masses, times)]
    trend = PooledFractal(t0).compute(masses, radii, times).trend
    assert [w[:2] for w in trend] == [[100.0, 150.0], [150.0, 200.0], [200.0, 225.0]]
    assert [w[2] for w in trend] == pytest.approx([2.0, 3.0, 3.0], abs=1e-9)
    few = PooledFractal(t0).compute([np.array([10.0, 20.0])], [np.array([3.0, 4.0])], [100.0]).trend
    assert few == [[100.0, 100.0, None]]


def test_fractal_trend_joins_a_lone_end_snapshot_to_the_window_before(rng):
    """Snapshots every 0.1 t0 from t0 to 2 t0, D_f = 2 before 1.5 t0 and 3 after: the last
    snapshot, on the edge of a third window, joins the second (a window of one end
    snapshot with few clusters gave D_f = 4.7 beside 2.0 in a run of the structure study)."""
    from wetmd.analysis.clusters import PooledFractal

    t0 = 100.0
    times = [100.0 + 10.0 * k for k in range(11)]
    masses = [rng.integers(10, 2000, 300).astype(float) for _ in times]
    radii = [m ** (0.5 if t < 150.0 else 1 / 3) for m, t in zip(masses, times)]
    trend = PooledFractal(t0).compute(masses, radii, times).trend
    assert [w[:2] for w in trend] == [[100.0, 150.0], [150.0, 200.0]]
    assert [w[2] for w in trend] == pytest.approx([2.0, 3.0], abs=1e-9)


def test_snapshot_statistics_of_a_spinning_chain_a_flying_dimer_and_two_singles():
    """Every number by hand: a straight tetramer (spacing 1) spinning at omega = 0.1 about z,
    a dimer flying at u = 1, two singles at rest; 12 ruptures so far."""
    from wetmd.analysis.snapshot import snapshot_statistics
    from wetmd.scene import Scene
    from wetmd.units import MASS

    scene = Scene.from_dict({"system": {"n_particles": 8, "boundaries": "walls-z"}})
    centre = np.full(3, scene.box_length / 2)
    offsets = np.array([-1.5, -0.5, 0.5, 1.5])
    points = np.vstack([centre + np.outer(offsets, [1, 0, 0]), centre + [0, 5, 0], centre + [1, 5, 0],
                        centre + [0, -6, 0], centre + [0, 0, 6]])
    velocities = np.zeros((8, 3))
    velocities[:4, 1] = 0.1 * offsets  # omega x r
    velocities[4:6, 0] = 1.0
    state = State(points, velocities, scene.box_length, bridges=np.array([(0, 1), (1, 2), (2, 3), (4, 5)]),
                  ruptures=12)
    stats = snapshot_statistics(state, scene)
    rotation = 0.5 * MASS * np.sum(offsets**2) * 0.1**2  # E_rot = I omega^2 / 2, I = m sum r^2
    kinetic = rotation + 0.5 * 2 * MASS * 1.0**2
    assert stats["temperature"] == pytest.approx(2 * kinetic / (3 * 8), rel=1e-12)
    assert stats["bridges_per_particle"] == 1.0
    assert stats["ruptures_per_particle"] == 1.5
    assert stats["cluster_count"] == 4
    assert stats["mean_cluster_mass"] == pytest.approx((16 + 4 + 1 + 1) / 8)
    assert stats["largest_cluster_coordination"] == 1.5
    # the chain and the dimer rotate about 2 axes each: T_rot = 2 E_rot / 4; T_tr = sum M V^2 / (3 x 4 clusters)
    assert stats["T_rot_over_T_tr"] == pytest.approx((2 * rotation / 4) / (2 * MASS * 1.0**2 / 12), rel=1e-9)
    assert sorted(stats["masses"]) == [1, 1, 2, 4]
    assert sorted(stats["radii"])[-1] == pytest.approx(np.sqrt(np.mean(offsets**2)), rel=1e-12)
