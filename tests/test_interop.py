"""Files other tools open: MDAnalysis reads our H5MD, ASE our extended XYZ; the H5MD units."""

import h5py
import numpy as np
import pytest
from helpers import small_run

from wetmd.cli import main
from wetmd.io.h5md import RunFile

SMALL = small_run(120, 0.3, quiet=True, sample_interval=0.05, snapshots=4)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """A real event-driven run with bridges in its later snapshots."""
    path = tmp_path_factory.mktemp("interop") / "run.h5md"
    assert main(["run", "--engine", "ed", "--out", str(path), *SMALL]) == 0
    return path


@pytest.mark.slow
def test_mdanalysis_reads_frames_positions_box_and_times(run_file):
    mda = pytest.importorskip("MDAnalysis")
    with h5py.File(run_file) as f:
        positions = f["particles/all/position/value"][:]
        velocities = f["particles/all/velocity/value"][:]
        times = f["particles/all/position/time"][:]
        edges = f["particles/all/box/edges/value"][:]
    universe = mda.Universe.empty(positions.shape[1], trajectory=False)
    universe.load_new(str(run_file), convert_units=False)  # docs/output.md's recipe
    assert universe.trajectory.n_frames == len(times) == 4
    for k, frame in enumerate(universe.trajectory):
        assert frame.time == pytest.approx(times[k], rel=1e-12)
        np.testing.assert_allclose(frame.positions, positions[k], rtol=0, atol=4e-6)  # float32 rounding at L ~ 20
        np.testing.assert_allclose(frame.velocities, velocities[k], rtol=2e-7, atol=1e-6)
        np.testing.assert_allclose(frame.dimensions, [*edges[k], 90, 90, 90], rtol=1e-6)
    universe.trajectory.close()


def test_units_follow_the_h5md_units_module(run_file):
    with h5py.File(run_file) as f:
        units = f["h5md/modules/units"]
        assert tuple(units.attrs["version"]) == (1, 0) and units.attrs["system"] == b"reduced"
        assert f["observables/temperature/value"].attrs["unit"] == b"dE"
        assert f["observables/temperature/time"].attrs["unit"] == b"tau"
        assert f["particles/all/box/edges/value"].attrs["unit"] == b"d"
        assert f["particles/all/diameter"].attrs["unit"] == b"d"
        assert "unit" not in f["observables/rupture_count/value"].attrs  # a count
        # MDAnalysis refuses unit strings outside its physical table: none on what it reads
        for name in ("position", "velocity"):
            for dataset in ("value", "time"):
                assert "unit" not in f[f"particles/all/{name}/{dataset}"].attrs
        assert f["particles/all/box/edges/step"][:].tolist() == f["particles/all/position/step"][:].tolist()


def test_chunks_fit_the_data(run_file):
    """One chunk per frame; the bridge list grows in chunks of 1024 pairs (it was 256 x 1 x 2:
    7.4 MB on disk for 87 kB of pairs in the default run)."""
    with h5py.File(run_file) as f:
        assert f["particles/all/position/value"].chunks == (1, 120, 3)
        assert f["connectivity/bridges/value"].chunks == (1, 1024, 2)
        assert f["observables/temperature/value"].chunks == (256,)


def test_old_files_with_fixed_box_edges_still_read(run_file, tmp_path):
    import shutil

    old = tmp_path / "old.h5"
    shutil.copy(run_file, old)
    with h5py.File(old, "r+") as f:
        length = f["particles/all/box/edges/value"][0, 0]
        del f["particles/all/box/edges"]
        f["particles/all/box"].create_dataset("edges", data=np.full(3, length))
    with RunFile(old) as a, RunFile(run_file) as b:
        assert a.box() == b.box()
        np.testing.assert_array_equal(a.snapshot(-1).positions, b.snapshot(-1).positions)


def test_ase_reads_the_xyz_export(run_file, tmp_path):
    ase_io = pytest.importorskip("ase.io")
    target = tmp_path / "run.xyz"
    assert main(["export", str(run_file), "--xyz", str(target)]) == 0
    frames = ase_io.read(target, index=":")
    with RunFile(run_file) as run:
        states = [run.snapshot(k) for k in range(run.snapshot_count)]
        length = run.box().length
    assert len(frames) == len(states) == 4
    for atoms, state in zip(frames, states):
        assert set(atoms.get_chemical_symbols()) == {"X"}
        np.testing.assert_array_equal(atoms.get_masses(), np.ones(120))
        np.testing.assert_allclose(atoms.positions, state.positions, rtol=0, atol=5e-9)  # ASE: 8 decimals
        np.testing.assert_allclose(atoms.get_velocities(), state.velocities, rtol=0, atol=5e-9)
        np.testing.assert_allclose(atoms.arrays["velo"], state.velocities, rtol=0, atol=5e-9)  # OVITO's column
        assert atoms.get_kinetic_energy() == pytest.approx(1.5 * 120 * state.temperature(), rel=1e-7)
        np.testing.assert_allclose(atoms.cell.lengths(), [length] * 3)
        assert atoms.pbc.tolist() == [True, True, False]
        assert atoms.info["Time"] == pytest.approx(state.time)
        assert atoms.arrays["radius"].tolist() == [0.5] * 120
        assert atoms.arrays["bridges"].sum() == 2 * len(state.bridges)
    assert len(states[-1].bridges) > 0  # the check above saw bridges
    clusters = frames[-1].arrays["cluster"]
    sizes = np.bincount(clusters)
    assert sizes[0] == sizes.max() and (np.diff(sizes) <= 0).all()  # 0 is the largest, then by mass


def test_export_does_not_overwrite_without_force(run_file, tmp_path, capsys):
    target = tmp_path / "run.xyz"
    target.write_text("keep")
    assert main(["export", str(run_file), "--xyz", str(target)]) == 2
    assert "pass --force" in capsys.readouterr().err and target.read_text() == "keep"
    assert main(["export", str(run_file), "--xyz", str(target), "--force"]) == 0
    assert target.read_text().startswith("120\n")


def test_mdanalysis_distances_respect_the_walls_with_the_documented_recipe(run_file):
    """MDAnalysis takes every H5MD box as periodic in x, y and z; docs/output.md's
    transformation doubles the frame's z edge, after which its minimum-image distances
    are wetmd's (periodic in x and y only) and none wraps across the walls."""
    mda = pytest.importorskip("MDAnalysis")
    from MDAnalysis.lib.distances import self_distance_array

    with RunFile(run_file) as run:
        box, state = run.box(), run.snapshot(-1)
    assert not box.periodic_z  # the fixture is a walls-z run

    def walls_in_z(ts):  # docs/output.md, "Walls in z"
        dims = ts.dimensions
        dims[2] *= 2
        ts.dimensions = dims
        return ts

    universe = mda.Universe.empty(state.n_particles, trajectory=False)
    universe.load_new(str(run_file), convert_units=False)
    universe.trajectory[-1]
    naive = self_distance_array(universe.atoms.positions, box=universe.dimensions)
    universe.trajectory.add_transformations(walls_in_z)
    universe.trajectory[-1]
    recipe = self_distance_array(universe.atoms.positions, box=universe.dimensions)
    i, j = np.triu_indices(state.n_particles, k=1)  # self_distance_array's order
    true = np.linalg.norm(box.minimum_image(state.positions[j] - state.positions[i]), axis=1)
    np.testing.assert_allclose(recipe, true, rtol=0, atol=1e-4)  # float32 positions
    assert (np.abs(naive - true) > 1.0).any()  # without it, pairs across the walls come out too close
    universe.trajectory.close()
