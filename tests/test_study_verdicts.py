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
