"""H5MD output: layout, round trip, files written by hand, and bad files."""

import h5py
import numpy as np
import pytest

from wetmd.initial import initial_state
from wetmd.io.h5md import H5MDWriter, RunFile, read_initial_state
from wetmd.scene import Scene


@pytest.fixture
def scene():
    return Scene.from_dict({"system": {"n_particles": 50}})


def write_run(path, scene, state):
    with H5MDWriter(path, scene, "ed") as writer:
        writer.write_sample(0, 0.0, {"temperature": 45.0, "rupture_count": 0, "dissipated_energy": 0.0})
        writer.write_snapshot(state)
        state2 = state.copy()
        state2.time, state2.step, state2.ruptures, state2.dissipated = 1.5, 10, 3, 3.0
        state2.bridges = np.array([[1, 4], [2, 3]])
        writer.write_sample(10, 1.5, {"temperature": 44.0, "rupture_count": 3, "dissipated_energy": 3.0})
        writer.write_snapshot(state2)
    return state2


def test_layout_and_round_trip(tmp_path, scene):
    state = initial_state(scene)
    later = write_run(tmp_path / "run.h5", scene, state)
    with h5py.File(tmp_path / "run.h5") as f:
        assert tuple(f["h5md"].attrs["version"]) == (1, 1)
        assert f["h5md/creator"].attrs["name"] == "wetmd"
        assert [b.decode() for b in f["particles/all/box"].attrs["boundary"]] == ["periodic", "periodic", "none"]
        assert f["particles/all/position/value"].shape == (2, 50, 3)
        assert f["observables/temperature/value"][:].tolist() == [45.0, 44.0]
        assert f["observables/rupture_count/value"].dtype == np.int64
    with RunFile(tmp_path / "run.h5") as run:
        assert run.scene == scene
        assert run.snapshot_count == 2
        first, last = run.snapshot(0), run.snapshot(-1)
        np.testing.assert_array_equal(first.positions, state.positions)
        assert len(first.bridges) == 0
        assert last.bridges.tolist() == later.bridges.tolist() == [[1, 4], [2, 3]]
        assert (last.time, last.step, last.ruptures, last.dissipated) == (1.5, 10, 3, 3.0)
        assert run.observable("temperature")[1].tolist() == [45.0, 44.0]


def test_never_overwrites_without_force(tmp_path, scene):
    path = tmp_path / "run.h5"
    write_run(path, scene, initial_state(scene))
    with pytest.raises(FileExistsError, match="pass --force"):
        H5MDWriter(path, scene, "md")
    H5MDWriter(path, scene, "md", overwrite=True).close()


def test_reads_a_hand_written_h5md_file(tmp_path, scene):
    """Another writer's file: time-independent datasets, no wetmd metadata."""
    state = initial_state(scene)
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.create_group("h5md").attrs["version"] = [1, 1]
        group = f.create_group("particles/atoms")
        box = group.create_group("box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = ["periodic", "periodic", "none"]
        box["edges"] = np.full(3, scene.box_length)
        group["position"] = state.positions + np.array([scene.box_length, 0, 0])  # unwrapped copy
        group["velocity"] = state.velocities
    loaded = read_initial_state(path, scene)
    np.testing.assert_allclose(loaded.positions, state.positions, atol=1e-12)
    np.testing.assert_array_equal(loaded.velocities, state.velocities)
    assert loaded.images[:, 0].tolist() == [1] * 50


def test_bad_initial_files(tmp_path, scene):
    not_hdf5 = tmp_path / "text.h5"
    not_hdf5.write_text("hello")
    with pytest.raises(ValueError, match="not a readable HDF5 file"):
        read_initial_state(not_hdf5, scene)
    empty = tmp_path / "empty.h5"
    h5py.File(empty, "w").close()
    with pytest.raises(ValueError, match="not an H5MD file"):
        read_initial_state(empty, scene)
    with pytest.raises(ValueError, match="no such file"):
        read_initial_state(tmp_path / "missing.h5", scene)

    state = initial_state(scene)
    run = tmp_path / "run.h5"
    write_run(run, scene, state)
    other = Scene.from_dict({"system": {"n_particles": 60}})
    with pytest.raises(ValueError, match="50 particles; the scene has system.n_particles = 60"):
        read_initial_state(run, other)
    with pytest.raises(ValueError, match="snapshot 5 out of range"):
        read_initial_state(run, scene, 5)

    overlapping = state.copy()
    overlapping.positions[1] = overlapping.positions[0] + [0.5, 0, 0]
    write_run(tmp_path / "overlap.h5", scene, overlapping)
    with pytest.raises(ValueError, match="closer than"):
        read_initial_state(tmp_path / "overlap.h5", scene)

    with h5py.File(run, "a") as f:
        f["particles/all/position/value"][0, 3, 1] = 1e300  # finite, but no image count holds it
    with pytest.raises(ValueError, match="beyond 2\\^52 box lengths"):
        read_initial_state(run, scene)

    with h5py.File(run, "a") as f:
        f["particles/all/velocity/value"][0, 3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        read_initial_state(run, scene)


def test_scene_keys_are_attributes(tmp_path, scene):
    write_run(tmp_path / "run.h5", scene, initial_state(scene))
    with h5py.File(tmp_path / "run.h5") as f:
        assert f["parameters/wetmd"].attrs["system.n_particles"] == 50
        assert f["parameters/wetmd"].attrs["capillary.film"] == "thin"
