"""The verdicts of validation/full_md and validation/clustered on paired seeds: "agree" for an
MD that follows the event-driven runs within their pairs' noise, "differ" for one known to
run a few per cent off, built on synthetic seeds with the studies' own seed counts and the
noise their reports measured (T per sample about 1 %, t0 ratios 0.1 %)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

STUDIES = Path(__file__).parent.parent / "validation"


def load(study: str):
    spec = importlib.util.spec_from_file_location(f"{study}_run", STUDIES / study / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def early_law(times, t0):
    return 45.0 * np.clip(1 - times / t0, 0.02, None) ** 2


@pytest.fixture(scope="module")
def full_md():
    return load("full_md")


def full_md_runs(full_md, scale: dict, seeds, t_end: float, rng) -> dict:
    """Synthetic run records of one (N, film, d_c): the event-driven seeds and the well law's,
    the MD's T and statistics scaled by `scale` (1 + a known error) and a paired noise."""
    n, film, dc = 2000, "thin", 1.07
    t0 = full_md.scene_of(n, film, dc, 1, t_end).t0
    times = np.linspace(0.0, t_end * t0, 101)
    runs = {}
    for s in seeds:
        ed_temperature = early_law(times, t0) * (1 + 0.01 * rng.standard_normal(101))
        past = {"temperature": 0.05, "bridges_per_particle": 2.5, "largest_cluster_coordination": 6.5}
        ed = {"time": times, "temperature": ed_temperature, "t0": t0 * (1 + 0.002 * rng.standard_normal()),
              "ruptures_per_particle": 60.0, "ruptures_since_t0": 6.0, "wall_s": 100.0, "energy_error": None,
              "past": {**past, "cluster_count": 200.0, "mean_cluster_mass": 30.0, "fractal_dimension_rg": 2.0,
                       "T_rot_over_T_tr": 0.5}}
        noise = lambda: 1 + 0.003 * rng.standard_normal()  # noqa: E731 (the pairs' own scatter)
        md = {**ed, "temperature": ed_temperature * scale.get("temperature", 1.0) * noise(), "t0": ed["t0"] * noise(),
              "ruptures_since_t0": ed["ruptures_since_t0"] * scale.get("ruptures", 1.0) * noise(),
              "energy_error": 0.0, "past": {k: v * scale.get(k, 1.0) * noise() for k, v in ed["past"].items()}}
        runs[(n, film, dc, s, None)], runs[(n, film, dc, s, "well")] = ed, md
    return runs


@pytest.mark.parametrize("t_end", [1.0, 3.0])
def test_full_md_agrees_for_a_faithful_md_and_differs_for_one_six_per_cent_warm(full_md, t_end):
    rng, seeds = np.random.default_rng(5), [1, 2, 3]
    good = full_md.row("well", "thin", 1.07, 2000, t_end, full_md_runs(full_md, {}, seeds, t_end, rng), seeds, "x")
    assert good["agrees"] is True, good["verdict_reason"]
    names = {c["name"] for c in good["checks"]}
    assert {"t0", "T, mean over the window", "T, largest excursion"} <= names
    assert ("ruptures since t0" in names) == (t_end > 1.0)  # never the ruptures since t = 0
    warm = full_md.row("well", "thin", 1.07, 2000, t_end,
                       full_md_runs(full_md, {"temperature": 1.06}, seeds, t_end, rng), seeds, "x")
    assert warm["agrees"] is False
    assert "T, mean over the window" in [c["name"] for c in warm["checks"] if c["ok"] is False]


def test_full_md_past_t0_differs_on_bridges_alone(full_md):
    """Past t0 a gas with 8 % more bridges but the right T differs on the bridges."""
    rng, seeds = np.random.default_rng(6), [1, 2, 3]
    off = full_md.row("well", "thin", 1.07, 2000, 3.0,
                      full_md_runs(full_md, {"bridges_per_particle": 1.08}, seeds, 3.0, rng), seeds, "x")
    assert off["agrees"] is False
    assert [c["name"] for c in off["checks"] if c["ok"] is False] == ["bridges per particle at 3 t0"]


def test_the_realistic_laws_carry_no_verdict(full_md):
    rng, seeds = np.random.default_rng(7), [1, 2, 3]
    runs = full_md_runs(full_md, {}, seeds, 1.0, rng)
    runs.update({(2000, "thin", 1.07, s, "willett"): runs[(2000, "thin", 1.07, s, "well")] for s in seeds})
    row = full_md.row("willett", "thin", 1.07, 2000, 1.0, runs, seeds, "x")
    assert row["agrees"] is None and row["checks"] == []


def clustered_results(clustered, scale: float, seeds, rng) -> list:
    """Synthetic continuations of every variant from 1.5 to 3 t0: (name, seed, t / t0, T, wall,
    statistics per check time), each MD's T and statistics scaled by `scale`."""
    times = np.linspace(clustered.START, clustered.END, 31)
    results = []
    for s in seeds:
        temperature = 0.1 * (times / clustered.START) ** -1.0 * (1 + 0.01 * rng.standard_normal(31))
        stats = {t: {stat: 1.0 + rng.uniform(0, 2) for stat in clustered.STATISTICS} for t in clustered.CHECK_TIMES}
        for name, (engine, _) in clustered.VARIANTS.items():
            factor = 1.0 if engine == "ed" else scale
            noise = (lambda: 1.0) if engine == "ed" else (lambda: 1 + 0.003 * rng.standard_normal())
            results.append((name, s, times.tolist(), (temperature * factor * noise()).tolist(),
                            100.0 if engine == "ed" else 10.0,
                            {t: {k: v * factor * noise() for k, v in row.items()} for t, row in stats.items()}))
    return results


def test_clustered_agrees_for_a_faithful_md_and_differs_for_one_seven_per_cent_off():
    clustered = load("clustered")
    rng, seeds = np.random.default_rng(8), [1, 2, 3]
    chosen = next(r for r in clustered.compare(clustered_results(clustered, 1.0, seeds, rng), seeds)
                  if r["variant"] == clustered.CHOSEN)
    assert clustered.passes(chosen) == []
    off = next(r for r in clustered.compare(clustered_results(clustered, 1.07, seeds, rng), seeds)
               if r["variant"] == clustered.CHOSEN)
    failed = clustered.passes(off)
    assert "T, mean over the window" in failed and f"temperature at {clustered.END:g} t0" in failed


@pytest.fixture(scope="module")
def many_body():
    return load("many_body")


def many_body_results(many_body, offsets: dict, seeds, rng):
    """Synthetic continuations: per seed the event-driven statistics at 3 t0 (the N = 500
    gas's: T 0.09, 6.6 bridges and coordination 6.7 per particle, seed spread 5 %) and, per
    row, the MD's: the seed's values plus `offsets[row]` (T relative, the others per
    particle) and a paired noise (0.5 % in T, 0.02 per particle)."""
    reference, results = {}, []
    for s in seeds:
        spread = 1 + 0.05 * rng.standard_normal()
        ed = {"temperature": 0.09 * spread, "bridges_per_particle": 6.6 * spread,
              "largest_cluster_coordination": 6.7 * spread}
        reference[s] = {"stats": ed, "wrap": 2.5}
        for row in many_body.ROWS:
            off = offsets.get(row, {})
            md = {"temperature": ed["temperature"] * (1 + off.get("T", 0.0) + 0.005 * rng.standard_normal()),
                  "bridges_per_particle": ed["bridges_per_particle"] + off.get("bridges", 0.0)
                  + 0.02 * rng.standard_normal(),
                  "largest_cluster_coordination": ed["largest_cluster_coordination"] + off.get("bridges", 0.0)
                  + 0.02 * rng.standard_normal()}
            results.append((row, s, 0, md, 0.05, 3.0 if row == "default" else None))
    return results, reference


ENDS = {"default": 3.0, "k1": 2.0, "k4": 3.0, "k16": 3.0, "fine": 3.0}
"""Where each row's runs end [t0] in the synthetic study (k1's before the event-driven wrap-around)."""


def test_many_body_holds_zero_for_a_faithful_md_and_fails_one_off_by_two_per_cent(many_body):
    """The default's and the stiffest row's intervals must hold 0: they do for an MD within its
    pairs' noise (six seeds), and not for a default 2 % warm or with 0.1 more bridges per
    particle; a coarse row off by 3 % alone does not fail the study (it is measured, not
    held)."""
    rng, seeds = np.random.default_rng(3), list(range(1, 7))
    for offsets in ({}, {"k1": {"T": 0.03}}):
        rows = many_body.rows_of(*many_body_results(many_body, offsets, seeds, rng), seeds, ENDS, "x")
        assert many_body.failures(rows) == [], offsets
    by_name = {r["row"]: r for r in rows}
    low, high = by_name["k1"]["T_diff_3t0_ci"]
    assert low > 0.0 and by_name["k1"]["T_diff_3t0"] == pytest.approx(0.03, abs=0.005)
    assert by_name["default"]["wrap_before_fraction"] == 0.0  # the MD at 3.0 t0, the event-driven run at 2.5
    assert by_name["k1"]["wrap_before_fraction"] == 0.5  # neither by 2 t0, where k1 ends here: a tie
    assert by_name["fine"]["wrap_before_fraction"] == 0.0  # not by its end, 3 t0; the reference at 2.5
    assert by_name["default"]["is_default"] and by_name["k16"]["core_stiffness_factor"] == 16
    for offsets, failing in (({"default": {"T": 0.02}}, "default: T_diff_3t0"),
                             ({"k16": {"bridges": 0.1}}, "k16: bridges_diff")):
        rows = many_body.rows_of(*many_body_results(many_body, offsets, seeds, rng), seeds, ENDS, "x")
        failed = many_body.failures(rows)
        assert any(f.startswith(failing) for f in failed), failed
