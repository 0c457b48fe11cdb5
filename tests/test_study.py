"""The validation studies' helper: provenance, reports, run reuse, seed statistics, verdicts."""

import json
import math
import subprocess

import numpy as np
import pytest

from wetmd import study
from wetmd.scene import Scene


def test_source_commit_is_head_inside_a_checkout_and_empty_outside(tmp_path):
    assert study.source_commit(tmp_path) == ""
    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git[:3] + ["init", "-q"], check=True)
    subprocess.run(git + ["commit", "-q", "--allow-empty", "-m", "x"], check=True)
    head = subprocess.run(git[:3] + ["rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert study.source_commit(repo) == head and len(head) >= 7
    script = repo / "run.py"
    script.write_text("")
    made = study.provenance(script, ["--n", "5"])
    assert made["commit"] == head and made["command"].endswith("run.py --n 5") and made["version"]


def test_write_report_writes_the_json_the_table_and_the_figure(tmp_path, capsys):
    plt = study.pyplot()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    study.write_report(tmp_path / "out", "study", {"commit": "abc", "value": np.float64(1.5),
                                                   "curve": np.arange(3)}, ["# Study", "", "| a |"], {"study.png": fig})
    assert json.loads((tmp_path / "out" / "study.json").read_text()) == {"commit": "abc", "value": 1.5,
                                                                         "curve": [0, 1, 2]}
    assert (tmp_path / "out" / "study.md").read_text() == "# Study\n\n| a |\n"
    assert (tmp_path / "out" / "study.png").read_bytes()[:4] == b"\x89PNG"
    assert capsys.readouterr().out == "# Study\n\n| a |\n"


def test_runs_folder_lies_in_the_run_cache(tmp_path, monkeypatch):
    monkeypatch.setenv(study.RUN_CACHE_ENV, str(tmp_path / "cache"))
    folder = study.runs_folder("structure")
    assert folder == tmp_path / "cache" / "structure" and folder.is_dir()


def test_seed_interval_is_students_t_by_hand():
    # three values 1, 2, 3: mean 2, s = 1, t(0.975, 2) = 4.302653: half width 4.302653 / sqrt(3)
    mean, (low, high) = study.seed_interval([1.0, 2.0, 3.0, math.nan, None])
    assert mean == 2.0 and high - mean == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    assert low == pytest.approx(2.0 - 4.302653 / math.sqrt(3), rel=1e-6)
    assert study.seed_interval([5.0], own_interval=(4.0, 6.5)) == (5.0, [4.0, 6.5])
    assert math.isnan(study.seed_interval([5.0])[1][0]) and math.isnan(study.seed_interval([])[0])


def test_paired_difference_by_hand():
    # ours / reference - 1 per seed: 0.1, 0.3: mean 0.2, s = 0.1414, se = 0.1
    made = study.paired_difference([1.1, 2.6], [1.0, 2.0])
    assert made["difference"] == pytest.approx(0.2) and made["paired_se"] == pytest.approx(0.1)
    # the reference's own noise: se of (1, 2) = 0.5 over its mean 1.5
    assert made["reference_noise"] == pytest.approx(0.5 / 1.5)
    absolute = study.paired_difference([1.1, 2.6], [1.0, 2.0], relative=False)
    assert absolute["difference"] == pytest.approx(0.35) and absolute["reference_noise"] == pytest.approx(0.5)


def test_verdict_sets_the_exit_status():
    assert study.verdict([]) == ("Every check passed.", 0)
    assert study.verdict(["xi", "D_f"], " at N = 32768") == ("Failed at N = 32768: xi, D_f.", 1)


def test_t0_failures_name_the_rows_off_their_tolerance(capsys):
    good = {"value": "a", "status": "done", "t0_fit": 101.0, "t0_theory": 100.0}
    off = {"value": "b", "status": "done", "t0_fit": 103.0, "t0_theory": 100.0}
    failed = {"value": "c", "status": "failed", "error": "boom"}
    assert study.t0_failures([good], 0.02, "x") == []
    assert study.t0_failures([good, off, failed], 0.02, "x") == ["x = b", "x = c"]
    printed = capsys.readouterr().out
    assert "x = b: t0 fitted 103, theory 100, +3.00% (tolerance 2%): FAIL" in printed and "boom" in printed


def test_ensure_reuses_a_complete_run_and_reads_its_wall_time(tmp_path):
    scene = Scene.from_dict({"system": {"n_particles": 20}, "run": {"t_end": 0.02, "snapshots": 2}})
    path = tmp_path / "ed.h5md"
    first, wall = study.ensure(scene, "ed", path)
    again, same = study.ensure(scene, "ed", path)
    assert again != first and same == wall == study.wall_time(path) and wall > 0


@pytest.mark.slow
def test_ensure_raises_a_stored_failure_again_without_rerunning_it(tmp_path, monkeypatch):
    """A run that stopped as untrustworthy stops the same way again: ensure raises its error
    from the file; the same scene with a looser guard runs."""
    from wetmd import runner
    from wetmd.errors import SimulationError

    strict = Scene.from_dict({"system": {"n_particles": 20}, "run": {"t_end": 0.02, "snapshots": 2},
                              "md": {"energy_tolerance": 1e-15}})
    path = tmp_path / "md.h5md"
    with pytest.raises(SimulationError, match="energy balance"):
        study.ensure(strict, "md", path)
    assert runner.failure(path, strict).startswith("failed: energy balance")
    made = runner.run_to_file
    monkeypatch.setattr(runner, "run_to_file", lambda *a, **k: pytest.fail("a stored failure was rerun"))
    with pytest.raises(SimulationError, match="made before|energy balance"):
        study.ensure(strict, "md", path)
    monkeypatch.setattr(runner, "run_to_file", made)
    looser = strict.replace(md={"energy_tolerance": 0.02})
    assert runner.failure(path, looser) is None
    # its checkpoint (from before the stop) is resumed under the looser guard
    assert study.ensure(looser, "md", path)[0] == "resumed" and runner.is_complete(path, looser)


def test_scene_is_the_default_with_the_given_sections():
    made = study.scene(system={"n_particles": 64}, capillary={"film": "thick"})
    assert made.n_particles == 64 and made["capillary"]["film"] == "thick"
    assert made.replace(system={"n_particles": Scene.default().n_particles}) == Scene.default().replace(
        capillary={"film": "thick"})


def test_listed_names_refuse_what_is_not_allowed(capsys):
    import argparse

    parser = argparse.ArgumentParser()
    assert study.listed(parser, "--films", "thin,thick", ("thin", "thick")) == ["thin", "thick"]
    with pytest.raises(SystemExit):
        study.listed(parser, "--laws", "shell,lj", ("shell", "well"))
    assert "--laws 'shell,lj': lj not among shell, well" in capsys.readouterr().err
