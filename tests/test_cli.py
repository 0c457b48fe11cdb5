"""The `wetmd` command line: runs, summaries, --initial, and one-line errors."""

import subprocess
import sys

import numpy as np
import pytest

from wetmd.cli import main
from wetmd.io.h5md import RunFile
from wetmd.scene import Scene

SMALL = ["--set", "system.n_particles=200", "--set", "run.t_end=0.02", "--set", "run.sample_interval=0.005"]


def test_default_scene_is_the_papers_thin_film_gas():
    scene = Scene.default()
    assert scene["capillary"]["film"] == "thin"
    assert scene["system"]["volume_fraction"] == 0.0195
    assert scene["system"]["temperature"] == 45.0
    assert scene.rupture_distance == 1.07


@pytest.mark.parametrize("engine", ["ed", "md"])
def test_run_writes_file_and_summary(tmp_path, capsys, engine):
    out = tmp_path / f"{engine}.h5md"
    assert main(["run", "--engine", engine, "--out", str(out), *SMALL]) == 0
    captured = capsys.readouterr()
    assert f"output written to {out}" in captured.out and "T / T0 =" in captured.out
    assert "energy balance" in captured.out and "tau/s" in captured.err  # the progress bar's fixed unit
    with RunFile(out) as run:
        time, temperature = run.observable("temperature")
        assert len(time) == 5 and temperature[0] == pytest.approx(45.0)
        assert run.metadata["engine"] == engine and run.metadata["status"] == "complete"
        assert run.snapshot_count == 5
        for name in ("kinetic_energy", "potential_energy", "dissipated_energy", "bridge_count", "rupture_count"):
            assert name in run.observable_names()


def test_initial_from_another_run(tmp_path, capsys):
    first = tmp_path / "first.h5"
    assert main(["run", "--engine", "ed", "--out", str(first), "--quiet", *SMALL]) == 0
    second = tmp_path / "second.h5"
    assert main(["run", "--engine", "md", "--out", str(second), "--quiet", "--initial", str(first),
                 "--initial-snapshot", "-1", *SMALL, "--set", "run.t_end=0.04"]) == 0
    with RunFile(first) as a, RunFile(second) as b:
        np.testing.assert_array_equal(a.snapshot(-1).velocities, b.snapshot(0).velocities)
        # the MD continues the event count of its initial state, in samples and snapshots alike
        start = a.snapshot(-1)
        assert start.step > 0
        f = b.file
        assert f["observables/temperature/step"][0] == f["particles/all/position/step"][0] == start.step
        assert b.snapshot(0).ruptures == start.ruptures


@pytest.fixture(scope="module")
def runs_to_continue(tmp_path_factory):
    """One short run of each engine (200 particles, to 0.02 t0), to continue from its last snapshot."""
    folder = tmp_path_factory.mktemp("continue")
    paths = {}
    for engine in ("ed", "md"):
        paths[engine] = folder / f"{engine}.h5md"
        assert main(["run", "--engine", engine, "--out", str(paths[engine]), "--quiet", *SMALL]) == 0
    return paths


@pytest.mark.parametrize("source", ["ed", "md"])
@pytest.mark.parametrize("engine", ["ed", "md"])
def test_continuation_from_a_snapshot_at_a_later_time(tmp_path, runs_to_continue, source, engine):
    """Either engine continues a snapshot at t > 0 of either engine's run: its samples
    start at the snapshot's time and follow the scene's sample grid after it, and the
    counters carry on from the snapshot."""
    out = tmp_path / "continued.h5md"
    assert main(["run", "--engine", engine, "--out", str(out), "--quiet", "--initial", str(runs_to_continue[source]),
                 "--initial-snapshot", "-1", *SMALL, "--set", "run.t_end=0.04"]) == 0
    with RunFile(runs_to_continue[source]) as a, RunFile(out) as b:
        start = a.snapshot(-1)
        t0 = b.scene.t0
        time, _ = b.observable("temperature")
        step = 1e-3  # the MD's times lie on its step grid (dt < 1e-3 here)
        assert start.time == pytest.approx(0.02 * t0, abs=step) and time[0] == start.time
        np.testing.assert_allclose(time[1:], [0.025 * t0, 0.03 * t0, 0.035 * t0, 0.04 * t0], atol=step)
        steps, ruptures = b.file["observables/rupture_count/step"][:], b.observable("rupture_count")[1]
        assert steps[0] == start.step and np.all(np.diff(steps) > 0)
        assert ruptures[0] >= start.ruptures and np.all(np.diff(ruptures) >= 0)
        assert b.snapshot(0).time == start.time and b.snapshot(-1).time == pytest.approx(0.04 * t0, abs=step)
        assert b.metadata["status"] == "complete"


@pytest.mark.parametrize("engine", ["ed", "md"])
def test_extend_run_continues_a_finished_run_from_its_last_snapshot(tmp_path, runs_to_continue, engine, monkeypatch):
    """`wetmd.runner.extend_run`: the continuation starts at the source's last snapshot
    (the same state, bit for bit, counters included), runs the source's scene to the later
    end, books every rupture (the event-driven energy balance K + U + E_diss holds to
    rounding across it) and is reused once complete, without reading the start state again."""
    import wetmd.initial
    from wetmd.runner import extend_run

    source, late = runs_to_continue[engine], tmp_path / "late.h5md"
    assert extend_run(source, late, ["run.t_end=0.04"]) == "done"

    def unread(*args):
        raise AssertionError("the reuse read the source's snapshot")

    monkeypatch.setattr(wetmd.initial, "snapshot_state", unread)
    assert extend_run(source, late, ["run.t_end=0.04"]) == "skipped (complete)"
    with RunFile(source) as a, RunFile(late) as b:
        start, first = a.snapshot(-1), b.snapshot(0)
        for name in ("positions", "velocities", "images", "bridges"):
            np.testing.assert_array_equal(getattr(start, name), getattr(first, name), err_msg=name)
        assert (first.time, first.ruptures, first.dissipated) == (start.time, start.ruptures, start.dissipated)
        assert b.scene == a.scene.with_overrides(["run.t_end=0.04"])
        assert b.metadata["engine"] == engine and b.metadata["status"] == "complete"
        energy = sum(b.observable(name)[1] for name in ("kinetic_energy", "potential_energy", "dissipated_energy"))
        assert b.observable("rupture_count")[1][-1] > start.ruptures
        if engine == "ed":
            np.testing.assert_allclose(energy, energy[0], rtol=1e-9)


def test_extend_run_needs_a_finished_run(tmp_path, runs_to_continue):
    from wetmd.runner import extend_run

    unfinished = tmp_path / "unfinished.h5md"
    unfinished.write_bytes(runs_to_continue["ed"].read_bytes())
    import h5py

    with h5py.File(unfinished, "r+") as f:
        f["parameters/wetmd"].attrs["status"] = "running"
    with pytest.raises(ValueError, match="not a finished run"):
        extend_run(unfinished, tmp_path / "late.h5md", ["run.t_end=0.04"])


def test_match_temperature_scales_the_velocities_once(tmp_path, runs_to_continue, capsys):
    """The event-driven snapshot's velocities, all scaled by one factor above 1 (the MD's
    cores hold some potential energy even in the dilute gas), the positions as they were."""
    out = tmp_path / "matched.h5md"
    assert main(["run", "--engine", "md", "--out", str(out), "--initial", str(runs_to_continue["ed"]),
                 "--initial-snapshot", "-1", "--match-temperature", *SMALL, "--set", "run.t_end=0.04"]) == 0
    assert "wetmd: velocities scaled by 1.0" in capsys.readouterr().out
    with RunFile(runs_to_continue["ed"]) as a, RunFile(out) as b:
        before, after = a.snapshot(-1), b.snapshot(0)
        ratio = after.velocities / before.velocities
        np.testing.assert_allclose(ratio, ratio[0, 0], rtol=1e-12)
        assert 1.0 < ratio[0, 0] < 1.01
        np.testing.assert_allclose(after.positions, before.positions, rtol=0, atol=1e-12)


def test_md_from_an_event_driven_snapshot_points_to_match_temperature(tmp_path, runs_to_continue, capsys):
    for source, hint in (("ed", True), ("md", False)):
        assert main(["run", "--engine", "md", "--out", str(tmp_path / f"from-{source}.h5md"), "--initial",
                     str(runs_to_continue[source]), "--initial-snapshot", "-1", *SMALL,
                     "--set", "run.t_end=0.04"]) == 0
        assert ("--match-temperature starts it at the snapshot's temperature" in capsys.readouterr().out) == hint


def test_continuation_must_start_before_the_end(tmp_path, runs_to_continue, capsys):
    assert main(["run", "--engine", "ed", "--out", str(tmp_path / "x.h5md"), "--initial",
                 str(runs_to_continue["ed"]), "--initial-snapshot", "-1", *SMALL]) == 2
    assert not (tmp_path / "x.h5md").exists()
    assert "at or after the run's end run.t_end = 0.02 t0" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["run", "--set", "system.n_particles=1"], "system.n_particles = 1: allowed is an integer 2 <= n_particles"),
    (["run", "missing.toml"], "cannot read scene file 'missing.toml'"),
    (["run", "--set", "capillary.film=wet"], "capillary.film = 'wet'"),
    (["run", "--initial", "nothing.h5"], "'nothing.h5': no such file"),
    (["run", "--match-temperature"], "--match-temperature: needs --initial and --engine md"),
])
def test_bad_input_is_one_line_exit_2(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_existing_output_needs_force(tmp_path, capsys):
    out = tmp_path / "run.h5md"
    out.write_bytes(b"")
    assert main(["run", "--engine", "ed", "--out", str(out), "--quiet", *SMALL]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert main(["run", "--engine", "ed", "--out", str(out), "--quiet", "--force", *SMALL]) == 0


def test_entry_point_runs_in_a_fresh_process(tmp_path):
    out = tmp_path / "run.h5md"
    result = subprocess.run(
        [sys.executable, "-m", "wetmd.cli", "run", "--engine", "md", "--out", str(out), *SMALL],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "T / T0" in result.stdout and out.exists()


def test_quiet_prints_nothing_not_even_warps_messages(tmp_path):
    """--quiet: no progress, no summary, and none of the native Warp start-up lines
    (a fresh process, so that Warp initialises inside the run)."""
    out = tmp_path / "run.h5md"
    result = subprocess.run(
        [sys.executable, "-m", "wetmd.cli", "run", "--engine", "md", "--out", str(out), "--quiet", *SMALL],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0 and out.exists()
    assert result.stdout == "" and result.stderr == ""


def test_quiet_still_prints_errors(capsys):
    assert main(["run", "--quiet", "--set", "system.n_particles=1"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "system.n_particles = 1" in captured.err


def test_default_output_name_is_h5md(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--engine", "ed", "--quiet", *SMALL]) == 0
    assert (tmp_path / "runs" / "default-ed-001.h5md").exists()


def test_scene_command_prints_a_scene_that_loads_back(tmp_path, capsys):
    from wetmd.md.model import MDModel
    from wetmd.scene import Scene

    assert main(["scene"]) == 0
    text = capsys.readouterr().out
    assert Scene.from_toml(text) == Scene.default()
    assert main(["scene", "--resolved", "--set", "capillary.film=thick"]) == 0
    resolved = capsys.readouterr().out
    scene = Scene.from_toml(resolved)  # the resolved values are comments: it still loads
    assert scene["capillary"]["film"] == "thick" and scene["md"]["shell_width"] is None
    assert f"# shell_width = {MDModel.of(scene).shell_width!r}  (default, resolved)" in resolved
    assert f"t0 (early law) [tau] = {scene.t0:.6g}" in resolved


def test_every_command_has_a_description_and_every_option_help():
    import argparse

    from wetmd.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in commands.choices.items():
        assert command.description and len(command.description) > 40, name
        formatter = command._get_formatter()
        for action in command._actions:
            assert action.help, f"wetmd {name} {action.option_strings or action.dest}: no help text"
            shown = formatter._expand_help(action) if action.help != argparse.SUPPRESS else ""
            assert shown.count("default") <= 1 and "(default: None)" not in shown, (name, shown)
    run = commands.choices["run"]._get_formatter()
    engine = next(a for a in commands.choices["run"]._actions if "--engine" in a.option_strings)
    assert run._expand_help(engine).endswith("(default: md)")
    scan_engine = next(a for a in commands.choices["scan"]._actions if "--engine" in a.option_strings)
    assert scan_engine.default == engine.default == "md"  # one default engine


def test_untrustworthy_run_stops_with_exit_3_and_a_readable_file(tmp_path, capsys):
    out = tmp_path / "soft.h5"
    # k = 100: cores overlap by far more than md.max_overlap at T0 = 45
    argv = ["run", "--out", str(out), "--quiet", *SMALL, "--set", "md.stiffness=100.0"]
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert "run stopped: cores overlap by" in err and "lower md.dt or raise md.stiffness" in err
    with RunFile(out) as run:
        assert run.metadata["status"].startswith("failed: cores overlap")
        assert len(run.observable("temperature")[0]) >= 1
