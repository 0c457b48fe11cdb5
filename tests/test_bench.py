"""`wetmd bench` runs end to end and reports rates and errors (no timing is asserted)."""

import json
import sys

import pytest

from wetmd.cli import main
from wetmd.md.model import MDModel


@pytest.mark.slow
def test_bench_reports_every_variant(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--sizes", "300", "--steps", "10", "--repeats", "1", "--ed-sizes", "200", "--regimes", "dilute",
                 "--out", str(out)]) == 0
    report = json.loads((out / "bench.json").read_text())
    row = report["md_throughput"][0]
    for variant in ("wet", "wet_thick", "dry", "bare", "wet_rebuild_every_step"):
        assert row[f"{variant}_particle_steps_per_s"] > 0
    assert "bare_over_bare" not in row  # no variant against itself
    for variant in ("wet", "wet_thick", "dry", "wet_rebuild_every_step"):  # each against the bare kernel
        assert row[f"{variant}_over_bare"] == pytest.approx(
            row[f"{variant}_particle_steps_per_s"] / row["bare_particle_steps_per_s"])
    assert row["wet_steps_per_rebuild"] > 1  # the Verlet list is reused between rebuilds
    assert abs(sum(row["wet_time_split"].values()) - 1) < 1e-9
    assert report["ed_throughput"][0]["events"] > 0
    assert "MD particle-steps per second" in (out / "bench.md").read_text()
    # the tables on the console, one line per measured row before them, no raw records there
    printed = capsys.readouterr().out
    assert (out / "bench.md").read_text() in printed and "{" not in printed
    assert "wetmd: dilute N = 300: wet " in printed and "wetmd: event-driven N = 200: " in printed
    records = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    assert records[0]["command"].startswith("wetmd bench") and records[1] == row and records[2] == \
        report["ed_throughput"][0]


def test_each_median_carries_its_spread_and_a_wide_one_is_flagged():
    """The spread of the timed blocks, (max - min) / median, beside each median: a cell
    "+-x %" and, above 10 %, a warning naming the variant and N."""
    from wetmd.bench import md_tables, median_and_spread, spread_warnings

    assert median_and_spread([1.0, 1.1, 0.8]) == (1.0, pytest.approx(0.3))
    row = {"regime": "dilute", "n": 1000, "wet_particle_steps_per_s": 1e6, "wet_spread": 0.3,
           "bare_particle_steps_per_s": 2e6, "bare_spread": 0.004, "wet_time_split": {"forces": 1.0},
           "output_cost_in_steps": {"sample": 1.0, "snapshot": 1.0, "checkpoint": 1.0}}
    warnings = spread_warnings([row])
    assert len(warnings) == 1 and warnings[0].startswith("wet at N = 1000 (dilute): its blocks spread by 30 %")
    table = "\n".join(md_tables("dilute", [row]))
    assert "| 1000 | 1.00 ±30 % ! | 2.00 |" in table


def test_one_name_per_law():
    """No two variants run the same scene (`wet` is the default law; each other law has one name)."""
    from wetmd.bench import VARIANTS, variant_scene

    scenes = [variant_scene(100, v).to_dict() for v in VARIANTS]
    assert all(scenes.count(scene) == 1 for scene in scenes)


def test_rupture_error_sweep_shrinks_with_dt():
    from wetmd.bench import rupture_error

    rows = rupture_error(fractions=(15, 60), laws=("shell",), films=("thin",), speeds=(3.1, 6.7), announce=None)
    assert rows[1]["mean_error_dE"] < rows[0]["mean_error_dE"] / 4


def test_bench_variants_ratios_and_output_cost(tmp_path):
    out = tmp_path / "bench"
    assert main(["bench", "--sizes", "300", "--steps", "10", "--repeats", "1", "--variants", "wet,wet_unsorted,dry",
                 "--regimes", "dilute", "--out", str(out)]) == 0
    report = json.loads((out / "bench.json").read_text())
    row = report["md_throughput"][0]
    assert "bare_particle_steps_per_s" not in row and row["wet_unsorted_particle_steps_per_s"] > 0
    assert set(row["output_cost_in_steps"]) == {"sample", "snapshot", "checkpoint"}
    assert all(cost > 0 for cost in row["output_cost_in_steps"].values())
    text = (out / "bench.md").read_text()
    assert "wet / wet_unsorted" in text and "dry / bare" not in text


def test_unknown_variant_is_a_clear_error(capsys):
    assert main(["bench", "--sizes", "300", "--variants", "wet,fast"]) == 2
    assert "--variants 'wet,fast': allowed are wet," in capsys.readouterr().err


@pytest.mark.parametrize("flag, value", [("--sizes", "-5"), ("--sizes", "1000,x"), ("--ed-sizes", "1"),
                                         ("--lammps-sizes", "2.5")])
def test_bad_sizes_name_their_flag(flag, value, capsys):
    assert main(["bench", flag, value]) == 2
    err = capsys.readouterr().err
    assert f"{flag} {value!r}: allowed are comma-separated particle counts >= 2" in err and "system." not in err


def test_output_fraction_counts_samples_snapshots_checkpoints():
    from wetmd.bench import output_fraction
    from wetmd.scene import Scene

    scene = Scene.from_dict({"run": {"t_end": 1.0, "sample_interval": 0.1, "snapshots": 3, "checkpoint_every": 5}})
    steps = scene.t_end / MDModel.of(scene).dt
    work = 10 * 11 + 100 * 3 + 1000 * 11 / 5  # 11 samples (t = 0 included), 3 snapshots, 2.2 checkpoints
    assert output_fraction({"sample": 10, "snapshot": 100, "checkpoint": 1000}, scene) == \
        pytest.approx(work / (work + steps), rel=1e-12)


def test_lammps_comparison_skips_cleanly_when_absent(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "lammps", None)  # import lammps raises ImportError
    out = tmp_path / "bench"
    assert main(["bench", "--sizes", "", "--lammps-sizes", "300", "--out", str(out)]) == 0
    assert "LAMMPS comparison skipped: LAMMPS not installed" in capsys.readouterr().out
    report = json.loads((out / "bench.json").read_text())
    assert report["lammps"] == [] and "not installed" in report["lammps_skipped"]
    assert "Skipped: LAMMPS not installed" in (out / "bench.md").read_text()


@pytest.mark.slow
def test_lammps_runs_the_same_scene(clustered_cache):
    """Where the `bench` extra is installed: LAMMPS' gran/hooke and the bare kernel follow
    the same trajectories (velocity Verlet, Hooke cores, same dt) to rounding, from the
    dilute gas and from the clustered reference (tiled to 512)."""
    from helpers import CLUSTERED_REFERENCE

    from wetmd.bench import lammps_throughput, start_lammps

    lmp, why = start_lammps()
    if lmp is None:
        pytest.skip(why)
    lmp.close()
    rows, skipped = lammps_throughput([400], steps=300, repeats=1, announce=None, reference=CLUSTERED_REFERENCE)
    assert skipped == "" and [(r["regime"], r["n"]) for r in rows] == [("dilute", 400), ("clustered", 512)]
    for row in rows:
        assert row["particles_that_collided"] > 20
        assert row["max_position_difference"] < 1e-9


@pytest.mark.slow
def test_bench_times_both_regimes(tmp_path, clustered_cache):
    """The clustered regime starts from the clustered reference (here of 64 particles, tiled
    to 512 for N = 500): nearly every particle has list neighbours and bridges there, few
    do in the dilute gas at t = 0; dry is not timed there (the reference is periodic: dry
    would be bare)."""
    from helpers import CLUSTERED_REFERENCE

    out = tmp_path / "bench"
    assert main(["bench", "--sizes", "500", "--steps", "10", "--repeats", "1", "--variants", "wet,dry,bare",
                 "--clustered-reference", str(CLUSTERED_REFERENCE), "--out", str(out)]) == 0
    report = json.loads((out / "bench.json").read_text())
    dilute, clustered = report["md_throughput"]
    assert (dilute["regime"], dilute["n"]) == ("dilute", 500)
    assert (clustered["regime"], clustered["n"]) == ("clustered", 8 * CLUSTERED_REFERENCE)
    assert "dry_particle_steps_per_s" in dilute and "dry_particle_steps_per_s" not in clustered
    assert clustered["wet_particle_steps_per_s"] > 0 and clustered["bare_particle_steps_per_s"] > 0
    assert clustered["active_fraction"] > 0.9 > 0.5 > dilute["active_fraction"]
    assert clustered["bridges_per_particle"] > 2.0 > 0.5 > dilute["bridges_per_particle"]
    # the well law's events at d_c: each round applies at least one, a step with events has a round
    events, rounds = clustered["wet_events_per_step"], clustered["wet_rounds_per_step"]
    assert events >= rounds > 0 and clustered["wet_candidates_per_step"] >= events
    text = (out / "bench.md").read_text()
    assert "the dilute gas at t = 0" in text and "the clustered gas at 1.5 t0" in text


def test_unknown_regime_is_a_clear_error(capsys):
    assert main(["bench", "--sizes", "300", "--regimes", "dilute,late"]) == 2
    assert "--regimes 'dilute,late': allowed are dilute, clustered" in capsys.readouterr().err
