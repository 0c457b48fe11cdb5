"""`wetmd compare` and `wetmd scan` (a real LocalCluster with two workers) on tiny scenes."""

import csv
import json

import numpy as np
import pytest
from helpers import small_run

from wetmd.cli import main

TINY = small_run(150, 0.1, quiet=True, snapshots=2)


@pytest.mark.slow
def test_compare_writes_report_and_reuses_runs(tmp_path, capsys):
    out = tmp_path / "cmp"
    # N = 300: at 150 a rounding-level change of the MD moves its t0 fit over 0.1 t0 by 1-2 %,
    # a third of the tolerance
    scene = [*TINY, "--set", "system.n_particles=300"]
    assert main(["compare", "--seeds", "2", "--out", str(out), *scene]) == 0
    result = json.loads((out / "comparison.json").read_text())
    for key in ("t0_md", "t0_ed", "t0_theory", "wall_time_s", "verdict", "checks", "excursion_tolerance"):
        assert key in result
    assert result["verdict"] == "agree", result["verdict_reason"]
    names = [c["name"] for c in result["checks"]]
    assert names == ["T, mean over the window", "T, largest excursion", "t0"]
    assert all(c["ok"] and c["interval"][0] <= c["mean"] <= c["interval"][1] for c in result["checks"])
    assert abs(result["checks"][0]["mean"]) < 0.03
    assert result["window_end_over_t0"] == 0.1  # the runs end at 0.1 t0: compared up to there, and said
    assert len(result["wall_time_s"]["md"]) == 2 and result["energy_error_max"]["ed"] < 1e-12
    for name in ("cooling", "deviation", "counts", "clusters"):
        assert (out / f"{name}.png").stat().st_size > 1000
    assert "verdict" in (out / "report.md").read_text()
    stamp = (out / "runs" / "seed1-md.h5md").stat().st_mtime
    assert main(["compare", "--seeds", "2", "--out", str(out), *scene]) == 0
    assert (out / "runs" / "seed1-md.h5md").stat().st_mtime == stamp  # complete runs are not redone


@pytest.mark.slow
def test_scan_on_a_local_cluster_with_a_failing_run(tmp_path, capsys):
    out = tmp_path / "scan"
    argv = ["scan", "--engine", "md", "--param", "md.stiffness", "--values", "125000.0,100.0", "--workers", "2",
            "--out", str(out), *TINY]
    assert main(argv) == 1  # one run failed: reported, not fatal
    with open(out / "scan.csv") as f:
        rows = {row["value"]: row for row in csv.DictReader(f)}
    assert rows["125000.0"]["status"] == "done" and float(rows["125000.0"]["t0_fit"]) > 100
    assert rows["100.0"]["status"] == "failed" and "cores overlap" in rows["100.0"]["error"]
    assert (out / "scan.png").exists() and "Failed runs" in (out / "scan.md").read_text()
    stored = json.loads((out / "scan.json").read_text())
    assert [row["value"] for row in stored] == [100.0, 125000.0]  # numbers, in numeric order
    assert isinstance(stored[1]["t0_fit"], float) and isinstance(stored[1]["coordination_mean"], list)
    # a rerun skips what is complete and retries what failed
    assert main(argv) == 1
    with open(out / "scan.csv") as f:
        rows = {row["value"]: row for row in csv.DictReader(f)}
    assert rows["125000.0"]["status"] == "skipped (complete)"


def test_scan_rejects_a_bad_key_naming_its_flags(capsys):
    assert main(["scan", "--param", "capillary.nope", "--values", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--param/--values 'capillary.nope=1': unknown key 'capillary.nope'" in err and "--set" not in err
    assert main(["scan", "--param", "system.n_particles", "--values", "1000,1", "--quiet"]) == 2
    assert "--param/--values: system.n_particles = 1" in capsys.readouterr().err


def test_reuse_only_a_run_of_the_same_scene(tmp_path):
    """A finished file is reused only for the scene it was made with: a changed key, or an
    MD default resolved differently (here a shell width from an older version), reruns."""
    import h5py

    from wetmd.runner import is_complete, run_to_file
    from wetmd.scene import Scene

    scene = Scene.from_dict({"system": {"n_particles": 50}, "run": {"t_end": 0.02, "sample_interval": 0.01},
                             "capillary": {"film": "thick"}, "md": {"force_law": "shell"}})
    path = tmp_path / "run.h5"
    run_to_file(scene, "md", path)
    assert is_complete(path) and is_complete(path, scene)
    assert not is_complete(path, scene.replace(system={"seed": 2}))
    with h5py.File(path, "r+") as f:  # as written by a version whose thick-film default was 0.02
        assert f["parameters/wetmd"].attrs["md_model.shell_width"] == 0.01
        f["parameters/wetmd"].attrs["md_model.shell_width"] = 0.02
    assert is_complete(path) and not is_complete(path, scene)
    with h5py.File(path, "r+") as f:  # older still: the resolved model was not recorded
        del f["parameters/wetmd"].attrs["md_model.shell_width"]
    assert not is_complete(path, scene)


@pytest.mark.slow
def test_compare_with_one_seed_gives_no_verdict(tmp_path, capsys):
    out = tmp_path / "one"
    assert main(["compare", "--seeds", "1", "--out", str(out), *TINY]) == 0
    result = json.loads((out / "comparison.json").read_text())
    assert result["verdict"] is None and "with one seed there is no interval" in result["verdict_reason"]
    assert all(c["ok"] is None for c in result["checks"])
    report = (out / "report.md").read_text()
    assert "**Verdict: none**" in report and "none (one seed)" in report
    assert "no interval: one seed" in report and "t <= 0.1 t0" in report


@pytest.mark.parametrize("verdict, status", [("agree", 0), ("differ", 1), (None, 0)])
def test_compare_exit_status_follows_the_verdict(verdict, status, monkeypatch, tmp_path):
    import wetmd.compare

    result = {"verdict": verdict, "verdict_reason": "r", "checks": [
        {"name": "t0", "mean": 0.1, "interval": [0.08, 0.12], "tolerance": 0.03, "seeds": 3, "where_t0": None}]}
    monkeypatch.setattr(wetmd.compare, "compare", lambda *a, **k: result)
    assert main(["compare", "--out", str(tmp_path), "--quiet"]) == status


@pytest.mark.slow
def test_scan_task_resumes_a_killed_run_from_its_checkpoint(tmp_path, monkeypatch):
    """A worker killed mid-run leaves a file and a checkpoint: the retry continues from it
    (bit for bit, as `wetmd run --resume` does) instead of starting again at t = 0."""
    from wetmd import runner
    from wetmd.scan import run_one
    from wetmd.scene import Scene

    scene = Scene.from_dict({"system": {"n_particles": 100}, "run": {"t_end": 0.05, "sample_interval": 0.005,
                                                                      "checkpoint_every": 2}})
    whole, killed = tmp_path / "whole.h5md", tmp_path / "killed.h5md"
    runner.run_to_file(scene, "ed", whole)
    real = runner.engine_class("ed")

    class Killed(real):
        def advance_to(self, t):
            if t > 0.03 * scene.t0:
                raise KeyboardInterrupt  # what the worker's death looks like from inside
            super().advance_to(t)

    monkeypatch.setattr(runner, "engine_class", lambda name: Killed)
    with pytest.raises(KeyboardInterrupt):
        runner.run_to_file(scene, "ed", killed)
    monkeypatch.undo()
    assert runner.resumable(killed, scene, "ed") and not runner.resumable(killed, scene, "md")
    assert not runner.resumable(killed, scene.replace(system={"seed": 5}), "ed")
    row = run_one(scene.to_toml(), "ed", str(killed))
    assert row["status"] == "resumed"
    from wetmd.io.h5md import RunFile

    with RunFile(whole) as a, RunFile(killed) as b:
        np.testing.assert_array_equal(a.observable("temperature")[1], b.observable("temperature")[1])
        np.testing.assert_array_equal(a.snapshot(-1).positions, b.snapshot(-1).positions)
