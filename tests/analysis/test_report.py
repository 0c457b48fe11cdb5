"""`wetmd analyze` end to end on a small event-driven run, and on bad files."""

import json

import h5py
import pytest

from wetmd.cli import main

KEYS = ["t0_theory", "t0_fit", "gamma_late", "percolation_time", "fractal_dimension_rg", "fractal_dimension_box",
        "coordination_final", "time", "temperature", "cluster_count", "cluster_mass_mean",
        "largest_cluster_fraction", "T_tr", "T_rot", "T_int", "dof_fraction_tr", "dof_fraction_rot",
        "dof_fraction_int", "T_tr_without_percolating", "growth_exponent_t0", "growth_exponent_t0_ci",
        "growth_exponent", "coordination_mean", "T_int_over_T_end"]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "small.h5"
    argv = ["run", "--engine", "ed", "--out", str(path), "--quiet", "--set", "system.n_particles=300",
            "--set", "run.t_end=1.0", "--set", "run.snapshots=4"]
    assert main(argv) == 0
    return path


@pytest.mark.slow
def test_analyze_writes_summary_and_figures(run_file, tmp_path, capsys):
    out = tmp_path / "analysis"
    assert main(["analyze", str(run_file), str(run_file), "--out", str(out), "--starts", "5"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["runs"]) == 2
    run = summary["runs"][0]
    for key in KEYS:
        assert key in run, key
    assert run["t0_fit"] == pytest.approx(run["t0_theory"], rel=0.05)
    assert len(run["cluster_count"]) == len(run["snapshot_time"]) == 4
    assert run["cluster_count"][0] == 300  # all singles at t = 0
    # the partition over every cluster divides all 3N degrees of freedom, at every snapshot
    for k in range(4):
        assert run["dof_fraction_tr"][k] + run["dof_fraction_rot"][k] + run["dof_fraction_int"][k] == \
            pytest.approx(1.0, rel=1e-12)
    assert run["dof_fraction_tr"][0] == 1.0 and run["T_rot"][0] is None  # singles only: no rotation (NaN)
    # T_int / T at the end: its parts' temperatures, weighted by their shares of the 3N, add up to T
    gas = sum(run[f"dof_fraction_{kind}"][-1] * (run[f"T_{kind}"][-1] or 0.0) for kind in ("tr", "rot", "int"))
    assert run["T_int"][-1] > 0 and run["T_int_over_T_end"] == pytest.approx(run["T_int"][-1] / gas, rel=1e-9)
    for name in ("cooling", "partition", "mass_distribution", "rg_mass", "largest_cluster", "coordination"):
        assert (out / f"{name}.png").stat().st_size > 1000
    assert "cooling.png" in (out / "summary.md").read_text()
    # no empty axes: the run ends at t0, so there is no cluster growth to draw, and the report says why
    assert not (out / "growth.png").exists()
    assert "growth.png: not drawn: no snapshot after t0 in any run" in (out / "summary.md").read_text()
    # a cluster of a few dozen particles gets no two-regime fit; the partition counts its clusters
    assert run["largest_cluster_mass"] < 500 and run["fractal_dimension_box"] is None
    assert run["fractal_dimension_partial_small"] is None and run["box_crossover_length"] is None
    assert run["multi_particle_clusters"][0] == 0 and run["multi_particle_clusters"][-1] > 0


def test_analyze_rejects_corrupt_files(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)  # an HDF5 signature and nothing behind it
    assert main(["analyze", str(bad)]) == 2
    assert "not a readable HDF5 file" in capsys.readouterr().err
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.create_group("particles/all")
    assert main(["analyze", str(other)]) == 2
    assert "not a wetmd run file" in capsys.readouterr().err


@pytest.mark.slow
def test_analyze_refuses_to_overwrite_and_names_a_file_out(run_file, tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["analyze", str(run_file), "--out", str(out), "--starts", "2"]) == 0
    assert main(["analyze", str(run_file), "--out", str(out), "--starts", "2"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert main(["analyze", str(run_file), "--out", str(out), "--starts", "2", "--force"]) == 0
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["analyze", str(run_file), "--out", str(blocker)]) == 2
    err = capsys.readouterr().err
    assert "is a file" in err and "Errno" not in err


@pytest.mark.slow
def test_missing_values_say_why(run_file, tmp_path, capsys):
    """The run ends at t0: no late regime, no percolation, too few clusters of mass >= 10
    for the binned D_f (one snapshot at t0, 300 particles), and the summary says so."""
    out = tmp_path / "why"
    assert main(["analyze", str(run_file), "--out", str(out), "--starts", "2"]) == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["gamma_late"] is None and summary["percolation_time"] is None and summary["reach_across_time"] is None
    assert "None" not in printed
    assert "gamma_late = not fitted: no late regime (T stays above 0.3 dE up to t = 1 t0)" in printed
    assert "no percolating cluster up to t = 1 t0" in (out / "summary.md").read_text()
    assert "no late-law fit" in (out / "summary.md").read_text()  # the cooling caption
    assert summary["fractal_dimension_rg"] is None and summary["fractal_dimension_rg_ci"] == [None, None]
    assert "fractal_dimension_rg = not fitted (fewer than 2 bins of 3+ clusters of mass >= 10)" in printed
    assert summary["growth_exponent_t0"] is None and summary["growth_exponent_scaling"] is None  # none after t0
    assert "growth_exponent_scaling = not fitted: 0 snapshots from 2 t0 to the percolation time" in printed
    assert "growth_exponent_t0 = not fitted: 0 snapshots after t0 before the largest cluster holds half the " \
        "particles, fewer than 5" in printed
    assert f"fractal_dimension_box = not fitted (largest cluster of {summary['largest_cluster_mass']} particles; " \
        "the two-regime fit needs 500+)" in printed


def test_fractal_interval_covers_a_known_dimension():
    import numpy as np

    from wetmd.analysis.clusters import fractal_dimension, fractal_dimension_interval

    rng = np.random.default_rng(3)
    masses = rng.integers(10, 1000, 400).astype(float)
    radii = 0.4 * masses ** (1 / 2.5) * np.exp(rng.normal(0, 0.1, 400))  # D_f = 2.5, 10 % scatter
    low, high = fractal_dimension_interval(masses, radii)
    assert low < 2.5 < high and high - low < 0.2
    assert low < fractal_dimension(masses, radii) < high


def test_binned_fit_is_not_set_by_the_many_small_clusters():
    """Many small clusters that are more compact (r_g ~ m^(1/3) below m = 30) and fewer
    large ones with D_f = 2: a fit over clusters from m = 3 (the former method) is pulled
    towards 3; the binned fit over m >= 10 reports about 2 with an interval around it, and
    its window."""
    import numpy as np

    from wetmd.analysis.clusters import fractal_dimension_interval, fractal_fit

    rng = np.random.default_rng(5)
    masses = np.round(3 * rng.pareto(1.0, 4000) + 3).clip(3, 3000)
    radii = np.where(masses < 30, 0.55 * masses ** (1 / 3) * 30 ** (1 / 2 - 1 / 3), 0.55 * masses ** 0.5)
    radii = radii * np.exp(rng.normal(0, 0.05, len(masses)))
    over_clusters = 1 / np.polyfit(np.log(masses), np.log(radii), 1)[0]
    fit = fractal_fit(masses, radii)
    assert over_clusters > 2.5 and fit.d_f == pytest.approx(2.0, abs=0.25)
    assert fit.window[0] >= 10 and fit.window[1] > 1000 and fit.bins >= 8
    groups = rng.integers(0, 5, len(masses))  # five snapshots
    low, high = fractal_dimension_interval(masses, radii, groups)
    assert low < fit.d_f < high and high - low < 0.6


@pytest.mark.slow
def test_a_saved_figure_carries_its_caption_beneath_it(tmp_path):
    """A figure read on its own says what it shows: the caption is printed under the axes,
    the PNG growing by its wrapped lines (a short caption: one line; a long one: more)."""
    import matplotlib.image

    from wetmd.plotting import CAPTION_CHARS_PER_INCH, FigureLog, pyplot

    plt = pyplot()
    log = FigureLog(tmp_path)
    heights = {}
    for name, caption in (("short.png", "one line"), ("long.png", "word " * (3 * CAPTION_CHARS_PER_INCH * 4 // 5))):
        fig, ax = plt.subplots(figsize=(4.0, 3.0))
        ax.plot([0, 1], [0, 1])
        log.save(fig, name, caption)
        heights[name] = matplotlib.image.imread(tmp_path / name).shape[0]
        fig.clf()
    assert heights["short.png"] > 3.0 * 110 and heights["long.png"] > heights["short.png"] + 2 * 0.16 * 110 - 2
    assert log.drawn == [("short.png", "one line"), ("long.png", "word " * (3 * CAPTION_CHARS_PER_INCH * 4 // 5))]


@pytest.mark.slow
def test_a_failed_run_is_named_and_its_samples_from_the_failure_on_left_out(tmp_path, capsys):
    """A run stopped by its energy guard (as `wetmd run` leaves it: status "failed: ...",
    the failing sample written): `analyze` names the failure on the console, in summary.md
    and summary.json, fits only what came before it, and fits no t0 from a handful of
    points."""
    from wetmd.io.h5md import RunFile

    run = tmp_path / "fail.h5md"
    assert main(["run", "--quiet", "--out", str(run), "--set", "system.n_particles=200", "--set", "run.t_end=0.5",
                 "--set", "run.sample_interval=0.01", "--set", "md.energy_tolerance=2e-4"]) == 3
    with RunFile(run) as f:
        written = f.observable("temperature")[0]
        failed_at = float(f.metadata["failed_at"])
    assert written[-1] == failed_at and len(written) >= 2
    capsys.readouterr()
    out = tmp_path / "analysis"
    assert main(["analyze", str(run), "--out", str(out), "--starts", "2"]) == 0
    captured = capsys.readouterr()
    assert "fail.h5md: this run FAILED (failed: energy balance broken at t = " in captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("failed: energy balance broken")
    assert summary["time"] == written[:-1].tolist()  # the failing sample left out
    assert "this run FAILED" in (out / "summary.md").read_text()
    assert summary["t0_fit"] is None and summary["t0_fit_samples"] == len(written) - 2  # t = 0 is not fitted
    assert f"t0_fit = not fitted ({len(written) - 2} points in 0 < t <= t0/2, fewer than 5)" in captured.out


@pytest.mark.slow
def test_a_complete_run_has_no_status_note_and_a_single_snapshot_value_says_so(run_file, tmp_path, capsys):
    """The run ends at t0: its D_f from r_g(m) rests on the last snapshot alone, and says so."""
    from dataclasses import replace

    from wetmd.analysis.run import analyze_run

    run = analyze_run(run_file, starts=2)
    assert run.status == "complete" and run.status_note() is None
    assert run.fractal.snapshots == 1  # the snapshot at t0 itself
    run.fractal.fit, run.fractal.interval = replace(run.fractal.fit, d_f=2.1), (1.8, 2.5)
    assert run.describe("fractal_dimension_rg") == "2.1 [1.8, 2.5] (from 1 snapshot in t0 <= t < t_p)"
    run.fractal.snapshots = 0
    assert "(from the last snapshot alone, before t0: no snapshot" in run.describe("fractal_dimension_rg")


def test_an_empty_panel_has_no_ticks_and_says_why_and_a_skipped_figure_is_listed(tmp_path):
    from wetmd.plotting import FigureLog, empty_panel, pyplot

    fig, ax = pyplot().subplots()
    empty_panel(ax, "nothing fitted")
    fig.canvas.draw()
    assert not any(label.get_visible() and label.get_text() for label in ax.get_xticklabels() + ax.get_yticklabels())
    assert [text.get_text() for text in ax.texts] == ["nothing fitted"]
    pyplot().close(fig)
    log = FigureLog(tmp_path)
    log.skip("growth.png", "no snapshot after t0")
    assert log.markdown() == ["growth.png: not drawn: no snapshot after t0.", ""]


@pytest.mark.slow
def test_a_snapshot_half_a_step_before_t0_counts_as_the_snapshot_at_t0(run_file, tmp_path):
    """The MD's snapshot scheduled at t0 lands on the step nearest it, up to half a step
    before: it is pooled for D_f as the event-driven engine's is, not taken as 'before t0'."""
    import shutil

    from wetmd.analysis.run import analyze_run

    early = tmp_path / "early.h5"
    shutil.copy(run_file, early)
    with h5py.File(early, "r+") as f:
        times = f["particles/all/position/time"]
        times[-1] = times[-1] * (1 - 1e-6)
    assert analyze_run(early, starts=2).fractal.snapshots == analyze_run(run_file, starts=2).fractal.snapshots == 1
