"""The `wetmd` command line: runs, summaries, --initial, and one-line errors."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import assignments, small_run

from wetmd.cli import main
from wetmd.io.h5md import RunFile
from wetmd.scene import Scene

SMALL = small_run(200, 0.02, sample_interval=0.005)


def test_default_scene_is_the_papers_thin_film_gas():
    scene = Scene.default()
    assert scene["capillary"]["film"] == "thin"
    assert scene["system"]["volume_fraction"] == 0.0195
    assert scene["system"]["temperature"] == 45.0
    assert scene.rupture_distance == 1.07


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["ed", "md"])
def test_run_writes_file_and_summary(tmp_path, capsys, engine):
    out = tmp_path / f"{engine}.h5md"
    assert main(["run", "--engine", engine, "--out", str(out), *SMALL]) == 0
    captured = capsys.readouterr()
    assert f"output written to {out}" in captured.out and "T / T0 =" in captured.out and "(T0 = 45 dE)" in captured.out
    assert "energy drift over the last 0.02 t0" in captured.out and "note:" not in captured.out  # a 0.02 t0 run
    assert "energy balance" in captured.out and "tau/s" in captured.err  # the progress bar's fixed unit
    with RunFile(out) as run:
        time, temperature = run.observable("temperature")
        assert len(time) == 5 and temperature[0] == pytest.approx(45.0)
        assert run.metadata["engine"] == engine and run.metadata["status"] == "complete"
        assert run.snapshot_count == 5
        for name in ("kinetic_energy", "potential_energy", "dissipated_energy", "bridge_count", "rupture_count"):
            assert name in run.observable_names()


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_md_from_an_event_driven_snapshot_points_to_match_temperature(tmp_path, runs_to_continue, capsys):
    for source, hint in (("ed", True), ("md", False)):
        assert main(["run", "--engine", "md", "--out", str(tmp_path / f"from-{source}.h5md"), "--initial",
                     str(runs_to_continue[source]), "--initial-snapshot", "-1", *SMALL,
                     "--set", "run.t_end=0.04"]) == 0
        assert ("--match-temperature starts it at the snapshot's temperature" in capsys.readouterr().out) == hint


def test_continuation_must_start_before_the_end(tmp_path, runs_to_continue, capsys, monkeypatch):
    """Refused before any work (the snapshot is not even made fit, the MD not relaxed for
    --match-temperature), with the run.t_end that would run it."""
    import wetmd.initial

    def no_work(*args, **kwargs):
        raise AssertionError("the state was prepared for a run that is refused")

    monkeypatch.setattr(wetmd.initial, "snapshot_state", no_work)
    for engine, extra in (("ed", []), ("md", ["--match-temperature"])):
        assert main(["run", "--engine", engine, "--out", str(tmp_path / "x.h5md"), "--initial",
                     str(runs_to_continue["ed"]), "--initial-snapshot", "-1", *extra, *SMALL]) == 2
        err = capsys.readouterr().err
        assert not (tmp_path / "x.h5md").exists()
        assert "at or after the run's end run.t_end = 0.02 t0" in err and "e.g. --set run.t_end=1 " in err


def test_a_foreign_state_sets_t0_by_its_own_temperature(tmp_path, capsys):
    """Another program's state at T = 0.88 dE (no wetmd metadata): T0 is that temperature,
    so the run's t0 is Eq. (6) at T0 = 0.88 and its first sample has T / T0 = 1; the run
    says where T0 came from, and that the scene is far below the checked regime."""
    source = tmp_path / "foreign.h5"
    _, velocities = foreign_h5md(source, n=216, length=21.0, speed=0.94)
    temperature = float(np.einsum("ij,ij->", velocities, velocities) / (3 * len(velocities)))
    out = tmp_path / "run.h5md"
    assert main(["run", "--engine", "ed", "--out", str(out), "--initial", str(source),
                 "--set", "run.t_end=0.1", "--set", "run.sample_interval=0.05"]) == 0
    printed = capsys.readouterr().out
    assert f"system.temperature={temperature:.12g} (T0: the state's own temperature)" in printed
    assert "note: T0 / dE = " in printed and "below 10" in printed
    with RunFile(out) as run:
        scene = run.scene
        time, t_series = run.observable("temperature")
    assert scene["system"]["temperature"] == pytest.approx(temperature, rel=1e-11)
    expected = Scene.default().replace(system={"temperature": temperature, "n_particles": 216,
                                               "volume_fraction": 216 * np.pi / (6 * 21.0**3)}).t0
    assert scene.t0 == pytest.approx(expected, rel=1e-9) and time[-1] == pytest.approx(0.1 * expected, rel=1e-9)
    assert t_series[0] / scene["system"]["temperature"] == pytest.approx(1.0, rel=1e-11)


def test_a_wetmd_source_passes_on_its_recorded_t0(tmp_path, capsys):
    """A run at T0 = 20 continued without --set: the continuation's T0 is the source's 20
    (its t0 the unit of the continuation), not the default 45 nor the snapshot's cooler T."""
    first = tmp_path / "warm.h5md"
    assert main(["run", "--engine", "ed", "--out", str(first), "--quiet", *SMALL,
                 "--set", "system.temperature=20.0"]) == 0
    second = tmp_path / "continued.h5md"
    assert main(["run", "--engine", "ed", "--out", str(second), "--initial", str(first), "--initial-snapshot", "-1",
                 "--set", "run.t_end=0.04", "--set", "run.sample_interval=0.005"]) == 0
    printed = capsys.readouterr().out
    assert "system.temperature=20 (T0: the source run's recorded T0)" in printed
    assert "system.volume_fraction=0.0195," in printed  # not 0.01950000000000001
    with RunFile(first) as a, RunFile(second) as b:
        assert b.scene["system"]["temperature"] == 20.0 and b.scene.t0 == pytest.approx(a.scene.t0, rel=1e-12)
        assert b.observable("temperature")[0][-1] == pytest.approx(0.04 * a.scene.t0, rel=1e-9)


@pytest.mark.parametrize("argv, message", [
    (["run", "--set", "system.n_particles=1"], "system.n_particles = 1: allowed is an integer 2 <= n_particles"),
    (["run", "missing.toml"], "cannot read scene file 'missing.toml'"),
    (["run", "--set", "capillary.film=wet"], "capillary.film = 'wet'"),
    (["run", "--initial", "nothing.h5"], "'nothing.h5': no such file"),
    (["run", "--match-temperature"], "--match-temperature: needs --initial and --engine md"),
    (["export", "nothing.h5md", "--xyz", "/nonexistent/dir/x.xyz"],
     "--xyz '/nonexistent/dir/x.xyz': the folder '/nonexistent/dir' does not exist"),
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


@pytest.mark.slow
def test_entry_point_runs_in_a_fresh_process_without_warps_cuda_warning(tmp_path):
    """An MD run on a CPU machine (a fresh process, so that Warp starts inside it): the
    summary, plain progress lines on a piped stderr, and nothing of Warp's start-up."""
    out = tmp_path / "run.h5md"
    result = subprocess.run(
        [sys.executable, "-m", "wetmd.cli", "run", "--engine", "md", "--out", str(out), *SMALL],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "T / T0" in result.stdout and out.exists()
    assert "CUDA" not in result.stderr and "Warp" not in result.stderr and "\r" not in result.stderr
    assert result.stderr.splitlines()[-1].startswith("wetmd: t = ")


@pytest.mark.slow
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


def test_default_output_name_is_h5md_and_names_the_set_keys(tmp_path, monkeypatch):
    """runs/<scene>-<each --set as key-value>-<engine>-NNN.h5md: a thick-film run is not
    named as the default scene's."""
    from wetmd.cli import run_stem

    monkeypatch.chdir(tmp_path)
    assert main(["run", "--engine", "ed", "--quiet", *SMALL, "--set", "capillary.film=thick"]) == 0
    assert main(["run", "--engine", "ed", "--quiet", *SMALL, "--set", "capillary.film=thick"]) == 0
    stem = "default-n_particles-200-t_end-0.02-sample_interval-0.005-film-thick"
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [f"{stem}-ed-001.h5md", f"{stem}-ed-002.h5md"]
    assert run_stem(None, []) == "default" and run_stem("scenes/my.toml", ["md.dt = 1e-4"]) == "my-dt-1e-4"
    assert run_stem(None, ["run.t_unit=time/x y"]) == "default-t_unit-time_x_y"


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


def foreign_h5md(path, n=64, length=12.0, boundary=("periodic", "periodic", "none"), seed=3, speed=3.0):
    """An H5MD file as another program writes one: particles/all position, velocity (each
    component normal, standard deviation `speed`) and a box, no /parameters/wetmd.
    Particles on a lattice (no overlaps, inside the walls)."""
    import h5py

    side = round(n ** (1 / 3))
    grid = (np.indices((side,) * 3).reshape(3, -1).T + 0.5) * (length / side)
    velocities = np.random.default_rng(seed).normal(0.0, speed, (n, 3))
    with h5py.File(path, "w") as f:
        f.create_group("h5md").attrs["version"] = np.array([1, 1])
        particles = f.create_group("particles/all")
        box = particles.create_group("box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array(boundary, dtype="S8")
        box.create_dataset("edges", data=np.full(3, length))
        for name, data in (("position", grid), ("velocity", velocities)):
            group = particles.create_group(name)
            group["value"] = data[None]
            group["step"] = np.array([0])
            group["time"] = np.array([0.0])
    return grid, velocities


@pytest.mark.parametrize("engine", ["ed", "md"])
def test_initial_reads_another_programs_h5md_and_takes_its_particles_and_box(tmp_path, capsys, engine):
    source = tmp_path / "foreign.h5"
    positions, velocities = foreign_h5md(source)
    out = tmp_path / "run.h5md"
    # no --set of N, phi or the boundaries: they come from the file (64 particles, L = 12, walls in z)
    assert main(["run", "--engine", engine, "--out", str(out), "--initial", str(source),
                 "--set", "run.t_unit=time", "--set", "run.t_end=0.5", "--set", "run.sample_interval=0.25"]) == 0
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and "from --initial: system.n_particles=64" in captured.out
    with RunFile(out) as run:
        scene, first = run.scene, run.snapshot(0)
    assert scene.n_particles == 64 and scene["system"]["boundaries"] == "walls-z"
    assert scene.box_length == pytest.approx(12.0, rel=1e-12)
    np.testing.assert_allclose(first.positions, positions, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(first.velocities, velocities)


def test_initial_from_a_periodic_run_keeps_the_sources_box_unless_set(tmp_path, capsys):
    first = tmp_path / "periodic.h5md"
    assert main(["run", "--engine", "ed", "--out", str(first), "--quiet", *SMALL,
                 "--set", "system.boundaries=periodic"]) == 0
    second = tmp_path / "second.h5md"
    # the scene file says N = 1000 (the default) and walls; the source has 200 particles, periodic
    assert main(["run", "--engine", "ed", "--out", str(second), "--quiet", "--initial", str(first),
                 "--initial-snapshot", "-1", "--set", "run.t_end=0.04", "--set", "run.sample_interval=0.01"]) == 0
    with RunFile(second) as run:
        assert run.scene.n_particles == 200 and run.scene["system"]["boundaries"] == "periodic"
    # what the user sets wins, and is then checked against the source
    assert main(["run", "--engine", "ed", "--out", str(tmp_path / "x.h5md"), "--quiet", "--initial", str(first),
                 "--set", "system.n_particles=300", "--set", "run.t_end=0.04"]) == 2
    assert "200 particles; the scene has system.n_particles = 300" in capsys.readouterr().err


def test_a_partial_scene_file_fills_in_the_default_scene(tmp_path, capsys):
    path = tmp_path / "thick.toml"
    path.write_text('[capillary]\nfilm = "thick"\n')
    assert main(["scene", str(path)]) == 0
    printed = Scene.from_toml(capsys.readouterr().out)
    assert printed == Scene.default().replace(capillary={"film": "thick"})
    assert printed.n_particles == 1000 and printed["run"]["t_end"] == 1.0 and printed["run"]["snapshots"] == 6


@pytest.mark.parametrize("make", ["missing", "not hdf5"])
def test_a_failed_analysis_leaves_no_folder_behind(tmp_path, capsys, make):
    run = tmp_path / "run.h5md"
    if make == "not hdf5":
        run.write_text("not an HDF5 file")
    for out in ([], ["--out", str(tmp_path / "x")]):
        assert main(["analyze", str(run), *out]) == 2
        assert "wetmd: error:" in capsys.readouterr().err
        assert sorted(p.name for p in tmp_path.iterdir()) == ([] if make == "missing" else ["run.h5md"])


def test_h5py_opens_a_run_file_that_wetmd_holds_open(tmp_path):
    import h5py

    out = tmp_path / "run.h5md"
    assert main(["run", "--engine", "ed", "--out", str(out), "--quiet", *SMALL]) == 0
    with RunFile(out) as run, h5py.File(out, "r") as f:
        assert f["parameters/wetmd"].attrs["status"] == run.metadata["status"] == "complete"


def test_a_file_being_written_has_a_status_and_h5py_reads_it(tmp_path):
    """From the first write on: status "running", readable by h5py in another process."""
    from wetmd.io.h5md import H5MDWriter

    out = tmp_path / "live.h5md"
    with H5MDWriter(out, Scene.default().with_overrides(assignments(SMALL)), "ed"):
        code = f"import h5py; print(h5py.File({str(out)!r}, 'r')['parameters/wetmd'].attrs['status'])"
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert result.returncode == 0 and result.stdout.strip() == "running", result.stderr
        with RunFile(out) as run:
            assert run.metadata["status"] == "running"


def test_a_second_writer_of_a_run_file_is_refused_and_the_first_file_kept(tmp_path):
    """Two writers of one file (a run resumed while a worker still writes it) would write
    over each other: the second is refused before it touches the file, whether it makes
    the file anew or reopens it, and the first goes on; once it closes, the lock is gone
    and the file can be written again."""
    from wetmd.errors import RunFileBusy
    from wetmd.io.h5md import H5MDWriter

    out = tmp_path / "shared.h5md"
    scene = Scene.default().with_overrides(assignments(SMALL))
    with H5MDWriter(out, scene, "ed") as first:
        with pytest.raises(RunFileBusy, match="being written by another process"):
            H5MDWriter(out, scene, "md", overwrite=True)
        with pytest.raises(RunFileBusy):
            H5MDWriter.reopen(out, 0)
        first.file["parameters/wetmd"].attrs["status"] = "complete"
    assert not (tmp_path / "shared.h5md.lock").exists()
    with RunFile(out) as run:
        assert run.metadata["status"] == "complete" and run.metadata["engine"] == "ed"  # not truncated by the second
    with H5MDWriter.reopen(out, 0):
        pass
    import h5py

    broken = tmp_path / "broken.h5md"
    h5py.File(broken, "w").close()  # HDF5, opened before the reopen fails: no run inside
    with pytest.raises(ValueError, match="not a wetmd run file"):
        H5MDWriter.reopen(broken, 0)
    assert not (tmp_path / "broken.h5md.lock").exists()  # a failed reopen gives its lock up


def test_version():
    result = subprocess.run([sys.executable, "-m", "wetmd.cli", "--version"], capture_output=True, text=True,
                            timeout=60)
    from importlib.metadata import version

    assert result.returncode == 0 and result.stdout.strip() == f"wetmd {version('wetmd')}"


def test_resume_of_a_complete_run_says_so(tmp_path, capsys):
    out = tmp_path / "run.h5md"
    assert main(["run", "--engine", "ed", "--out", str(out), "--quiet", *SMALL]) == 0
    assert not (tmp_path / "run.h5md.checkpoint").exists()  # a complete run keeps no checkpoint
    assert main(["run", "--resume", str(out)]) == 0
    assert f"{out} is already complete; nothing to resume" in capsys.readouterr().out


@pytest.mark.slow
def test_a_continuations_summary_counts_its_own_steps_with_units(tmp_path, capsys):
    first = tmp_path / "first.h5md"
    assert main(["run", "--engine", "ed", "--out", str(first), "--quiet", *SMALL]) == 0
    with RunFile(first) as run:
        source_events = run.snapshot(-1).step
    second = tmp_path / "second.h5md"
    assert main(["run", "--engine", "md", "--out", str(second), "--initial", str(first), "--initial-snapshot", "-1",
                 *SMALL, "--set", "run.t_end=0.04", "--match-temperature"]) == 0
    out = capsys.readouterr().out
    with RunFile(second) as run:
        start, end = run.snapshot(0), run.snapshot(-1)
    assert source_events > 0 and start.step == source_events  # the file continues the source's count
    line = next(s for s in out.splitlines() if "engine md:" in s)
    assert f"t = {start.time:.6g} to {end.time:.6g} tau, {end.step - source_events} steps in" in line
    assert "s of wall time" in line and "dE of kinetic energy added" in out


@pytest.mark.slow
def test_scene_resolved_is_true_to_the_run(tmp_path, capsys):
    """The counts `scene --resolved` prints are the run's: its samples, its snapshots (S =
    15 samples into 11 snapshots: not evenly spaced, as docs/output.md says), and MD steps
    within the printed bounds of the adaptive core."""
    import re

    short = ["--set", "system.n_particles=200", "--set", "run.t_end=0.15", "--set", "run.sample_interval=0.01",
             "--set", "run.snapshots=11"]
    assert main(["scene", "--resolved", *short]) == 0
    resolved = capsys.readouterr().out
    number = lambda name: int(re.search(rf"{name} = (\d+)", resolved).group(1))  # noqa: E731
    most, least = map(int, re.search(r"MD steps to t_end: at most (\d+) .* at least (\d+)", resolved).groups())
    out = tmp_path / "run.h5md"
    assert main(["run", "--engine", "md", "--out", str(out), "--quiet", *short]) == 0
    with RunFile(out) as run:
        samples, _ = run.observable("temperature")
        snapshots = run.snapshot_times()
        steps = run.snapshot(-1).step
    assert len(samples) == number("samples") == 16 and len(snapshots) == number("snapshots") == 11
    gaps = np.round(np.diff(snapshots) / np.diff(samples)[0]).astype(int)
    assert sorted(set(gaps.tolist())) == [1, 2]  # 15 samples over 10 gaps
    assert least <= steps <= most


def test_run_help_does_not_promise_a_default_for_a_missing_scene_file(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "it must exist" in text and "a missing file" not in text
