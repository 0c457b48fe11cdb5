"""Checkpoints and resume: bit for bit against an uninterrupted run; kills and signals."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import assignments, small_run

from wetmd.cli import main
from wetmd.io.checkpoint import checkpoint_path, read_checkpoint, write_checkpoint
from wetmd.io.h5md import RunFile
from wetmd.runner import is_complete, run_to_file
from wetmd.scene import Scene

SCENE = small_run(200, 0.04, sample_interval=0.004, checkpoint_every=2, snapshots=3)


def contents(path):
    """Every observable and the last snapshot of a run file, as arrays."""
    with RunFile(path) as run:
        data = {name: run.observable(name) for name in run.observable_names() if "per_second" not in name}
        last = run.snapshot(-1)
        return data, last, run.snapshot_count


def run_until_crash(engine: str, crash_at: float, arguments: list, monkeypatch) -> None:
    """`wetmd run --engine engine *arguments` with an engine that raises OSError when asked
    to go past time `crash_at` (the run exits with status 2, its checkpoint left behind)."""
    from wetmd import runner

    real = runner.engine_class(engine)

    class Crashing(real):
        def advance_to(self, t):
            if t > crash_at:
                raise OSError("simulated crash")
            super().advance_to(t)

    monkeypatch.setattr(runner, "engine_class", lambda name: Crashing)
    assert main(["run", "--engine", engine, "--quiet", *arguments]) == 2
    monkeypatch.undo()


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["ed", "md"])
def test_resume_after_a_crash_is_bit_for_bit(engine, tmp_path, monkeypatch, capsys):
    whole = tmp_path / "whole.h5"
    assert main(["run", "--engine", engine, "--out", str(whole), "--quiet", *SCENE]) == 0

    broken = tmp_path / "broken.h5"
    crash_at = Scene.default().with_overrides(assignments(SCENE)).t0 * 0.025
    run_until_crash(engine, crash_at, ["--out", str(broken), *SCENE], monkeypatch)
    _, _, driver = read_checkpoint(checkpoint_path(broken))[1:]
    assert 0 < driver["next_sample"] < 11  # a checkpoint midway

    assert main(["run", "--resume", str(broken), "--quiet"]) == 0
    (a, last_a, count_a), (b, last_b, count_b) = contents(whole), contents(broken)
    assert a.keys() == b.keys() and count_a == count_b == 3
    for name in a:
        np.testing.assert_array_equal(a[name][0], b[name][0], err_msg=name)
        np.testing.assert_array_equal(a[name][1], b[name][1], err_msg=name)
    np.testing.assert_array_equal(last_a.positions, last_b.positions)
    np.testing.assert_array_equal(last_a.velocities, last_b.velocities)
    np.testing.assert_array_equal(last_a.bridges, last_b.bridges)


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    scene = Scene.default()
    path = tmp_path / "run.h5.checkpoint"
    write_checkpoint(path, scene, "ed", {"x": np.arange(3.0), "time": 1.0}, {"next_sample": 1})
    import h5py

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(h5py.Group, "create_dataset", full_disk)
    with pytest.raises(OSError, match="No space left"):
        write_checkpoint(path, scene, "ed", {"x": np.arange(5.0), "time": 2.0}, {"next_sample": 2})
    monkeypatch.undo()
    _, _, saved, driver = read_checkpoint(path)
    assert saved["time"] == 1.0 and saved["x"].tolist() == [0.0, 1.0, 2.0] and driver["next_sample"] == 1
    assert not list(tmp_path.glob("*.tmp"))


def test_full_disk_is_a_clear_error(tmp_path, monkeypatch, capsys):
    from wetmd.io import h5md

    def full_disk(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(h5md.H5MDWriter, "write_snapshot", full_disk)
    assert main(["run", "--engine", "ed", "--out", str(tmp_path / "r.h5"), "--quiet", *SCENE]) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err


def test_resume_errors(tmp_path, capsys):
    assert main(["run", "--resume", str(tmp_path / "none.h5")]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    assert main(["run", "--resume", "x.h5", "--set", "system.seed=3"]) == 2
    assert "--resume takes the scene" in capsys.readouterr().err


def start(out, *extra):
    args = [sys.executable, "-m", "wetmd.cli", "run", "--engine", "ed", "--out", str(out), "--quiet",
            "--set", "system.n_particles=2000", "--set", "run.t_end=2.0", "--set", "run.sample_interval=0.005",
            "--set", "run.checkpoint_every=4", *extra]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(path, timeout=120):
    deadline = time.time() + timeout
    while not path.exists():
        assert time.time() < deadline, f"{path} never appeared"
        time.sleep(0.2)


@pytest.mark.slow
def test_sigkill_leaves_a_readable_file_and_a_checkpoint(tmp_path):
    out = tmp_path / "killed.h5"
    proc = start(out)
    wait_for(checkpoint_path(out))
    time.sleep(3)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)  # reaps it and closes its pipes
    with RunFile(out) as run:
        t, temperature = run.observable("temperature")
        assert len(t) >= 2 and np.all(np.isfinite(temperature))
    _, _, _, driver = read_checkpoint(checkpoint_path(out))
    # the checkpoint is at most checkpoint_every samples behind the file
    assert len(t) - int(driver["next_sample"]) <= 4
    # and the killed run can be continued (a short run: shorten nothing, just check it proceeds)
    resumed = subprocess.Popen([sys.executable, "-m", "wetmd.cli", "run", "--resume", str(out), "--quiet"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(4)
    resumed.send_signal(signal.SIGINT)
    _, err = resumed.communicate(timeout=60)
    assert resumed.returncode in (0, 130), err
    with RunFile(out) as run:
        assert len(run.observable("temperature")[0]) > int(driver["next_sample"])


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_cleanly_with_a_checkpoint(tmp_path, sig):
    out = tmp_path / "stopped.h5"
    proc = start(out)
    wait_for(checkpoint_path(out))
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "checkpoint written, continue with wetmd run --resume" in err and "Traceback" not in err
    with RunFile(out) as run:
        assert run.metadata["status"].startswith("interrupted at t =")
        samples = len(run.observable("temperature")[0])
    _, _, _, driver = read_checkpoint(checkpoint_path(out))
    assert int(driver["next_sample"]) == samples  # the checkpoint is at the last sample written


ADAPTIVE = ["--set", "system.n_particles=200", "--set", "system.volume_fraction=0.2", "--set", "run.t_end=1.0",
            "--set", "run.sample_interval=0.05", "--set", "run.checkpoint_every=3", "--set", "run.snapshots=2",
            "--set", "md.adaptive_stiffness=true"]


@pytest.mark.slow
def test_adaptive_stiffness_run_resumes_bit_for_bit(tmp_path, monkeypatch):
    """A dense gas cooling to a fraction of T0 by t0 softens its cores at samples; a
    run killed after the first softening continues bit for bit, at the stiffness and dt
    in force at its checkpoint."""
    whole = tmp_path / "whole.h5md"
    assert main(["run", "--engine", "md", "--out", str(whole), "--quiet", *ADAPTIVE]) == 0
    with RunFile(whole) as run:
        time, stiffness = run.observable("stiffness")
        _, step = run.observable("time_step")
        scene = run.scene
    assert is_complete(whole, scene)  # the file records the scene's model, not the last softened one
    assert stiffness[0] == 1.25e5 and len(set(stiffness)) >= 3  # softened at least twice
    assert np.all(np.diff(stiffness) <= 0) and np.all(stiffness[1:] * step[1:] ** 2 == pytest.approx(1.25e5 * step[0] ** 2))
    crash_at = time[np.argmax(stiffness < 1.25e5) + 2]  # two samples after the first change

    broken = tmp_path / "broken.h5md"
    run_until_crash("md", crash_at, ["--out", str(broken), *ADAPTIVE], monkeypatch)
    saved = read_checkpoint(checkpoint_path(broken))[2]
    assert int(saved["level"]) >= 1  # the checkpoint holds a softened core
    assert main(["run", "--resume", str(broken), "--quiet"]) == 0
    (a, last_a, _), (b, last_b, _) = contents(whole), contents(broken)
    for name in a:
        np.testing.assert_array_equal(a[name][1], b[name][1], err_msg=name)
    np.testing.assert_array_equal(last_a.positions, last_b.positions)


@pytest.mark.slow
def test_a_finished_run_is_reused_whatever_the_other_engine_section_says(tmp_path):
    """An event-driven run reads no md key, an MD run no ed key: a change there (a new MD
    default, say) leaves a finished run reusable, while a key the engine reads does not."""
    scene = Scene.default().with_overrides(assignments(SCENE))
    for engine, other, own in (("ed", {"md": {"adaptive_stiffness": False, "stiffness": 2e5}},
                                {"ed": {"cell_size": 1.5}}),
                               ("md", {"ed": {"cell_size": 1.5}}, {"md": {"stiffness": 2e5}})):
        path = tmp_path / f"{engine}.h5md"
        run_to_file(scene, engine, path)
        assert is_complete(path, scene) and is_complete(path, scene.replace(**other))
        assert not is_complete(path, scene.replace(**own))
        assert not is_complete(path, scene.replace(system={"seed": 2}))


@pytest.mark.slow
def test_a_run_stopped_by_a_guard_continues_under_a_looser_one(tmp_path):
    """The guards (energy and drift tolerances, max_overlap) decide whether a run stops,
    never its trajectory: a run stopped by a stricter max_overlap continues from its last
    checkpoint under the default one, bit for bit the uninterrupted run, and records the
    scene it finished under; a finished run is reused under guards as loose or looser."""
    from wetmd.errors import SimulationError
    from wetmd.runner import ensure_run

    # a guard the run first breaks at a sample past a checkpoint (every second sample): the
    # first seed whose deepest overlap sets a new record after sample 2
    for seed in range(1, 9):
        scene = Scene.default().with_overrides(assignments(SCENE) + [f"system.seed={seed}"])
        whole = tmp_path / f"whole-{seed}.h5md"
        run_to_file(scene, "md", whole)
        with RunFile(whole) as run:
            _, overlap = run.observable("max_overlap")
        k = next((k for k in range(3, len(overlap)) if overlap[k] > overlap[:k].max()), None)
        if k is not None:
            break
    assert k is not None, "no seed's run sets a new record of overlap after its first checkpoint"
    strict = scene.replace(md={"max_overlap": float(overlap[:k].max() + overlap[k]) / 2})
    assert is_complete(whole, scene) and is_complete(whole, scene.replace(md={"max_overlap": 0.5}))
    assert not is_complete(whole, strict) and not is_complete(whole, scene.replace(system={"seed": seed + 1}))

    broken = tmp_path / "broken.h5md"
    with pytest.raises(SimulationError, match="cores overlap"):
        run_to_file(strict, "md", broken)
    assert not is_complete(broken, scene)
    with pytest.raises(ValueError, match="another scene"):
        from wetmd.runner import resume_file

        resume_file(broken, scene=scene.replace(system={"seed": seed + 1}))
    assert ensure_run(scene, "md", broken) == "resumed"
    assert is_complete(broken, scene) and not is_complete(broken, strict)
    assert not checkpoint_path(broken).exists() and not checkpoint_path(whole).exists()  # complete: removed
    (a, last_a, _), (b, last_b, _) = contents(whole), contents(broken)
    for name in a:
        np.testing.assert_array_equal(a[name][1], b[name][1], err_msg=name)
    np.testing.assert_array_equal(last_a.positions, last_b.positions)
