"""`wetmd bench` runs end to end and reports rates and errors (no timing is asserted)."""

import json

from wetmd.cli import main


def test_bench_reports_every_variant(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--sizes", "300", "--steps", "10", "--repeats", "1", "--ed-sizes", "200",
                 "--out", str(out)]) == 0
    report = json.loads((out / "bench.json").read_text())
    row = report["md_throughput"][0]
    for variant in ("wet", "wet_thick", "dry", "bare", "wet_rebuild_every_step"):
        assert row[f"{variant}_particle_steps_per_s"] > 0
    assert row["bare_over_bare"] == 1.0 and row["verlet_list_gain"] > 0
    assert abs(sum(row["wet_time_split"].values()) - 1) < 1e-9
    assert report["ed_throughput"][0]["events"] > 0
    assert "MD particle-steps per second" in (out / "bench.md").read_text()


def test_rupture_error_sweep_shrinks_with_dt():
    from wetmd.bench import rupture_error

    rows = rupture_error(fractions=(15, 60), laws=("shell",), films=("thin",), speeds=(3.1, 6.7), announce=None)
    assert rows[1]["mean_error_dE"] < rows[0]["mean_error_dE"] / 4
