"""Analysis of whole runs: every observable of the paper from an H5MD file of either engine.

`analyze_run` reads one run file and returns its `RunSummary`; `write_report` draws the
figures for one or several runs on shared axes and writes ``summary.json`` and
``summary.md``.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np

from ..io.h5md import RunFile
from ..records import finite_or_none
from .clusters import BINS_PER_DECADE, FRACTAL_MIN_MASS, Clusters, PooledFractal
from .cooling import CoolingFit
from .growth import GrowthFits
from .structure import LargestCluster
from .summary import (
    ASYMPTOTIC_TEMPERATURE,
    SUMMARY_KEYS,
    Coordination,
    RunSummary,
    SnapshotSeries,
)

ON_SCHEDULE = 1e-4
"""Relative tolerance of a snapshot's time against its schedule: the MD's snapshot at t0
lands on the step nearest t0, up to half a step (about 1e-5 t0) before it."""


def analyze_run(path: str | Path, starts: int = 100, seed: int = 0) -> RunSummary:
    """The `RunSummary` of one run file: cooling fits, clusters per snapshot, partition,
    structure; `starts` partial clusters grown in the largest cluster, `seed` of their
    random members and of the bootstrap. A failed run's samples from the failure on are
    left out.

    Raises `ValueError` for a file that is not a readable wetmd run.
    """
    with RunFile(path) as run:
        scene = run.scene
        if scene is None:
            raise ValueError(f"{str(path)!r} has no /parameters/wetmd scene: not a wetmd run file")
        time, temperature = run.observable("temperature")
        if len(time) < 2:
            raise ValueError(f"{str(path)!r}: fewer than 2 samples of the temperature (truncated run?)")
        snapshot_times = run.snapshot_times()
        metadata = run.metadata
        status = metadata.get("status", "complete")
        if status.startswith("failed"):  # the samples from the failure on are not to be trusted
            failed_at = float(metadata.get("failed_at", time[-1]))  # files before failed_at: the last sample
            time, temperature = time[time < failed_at], temperature[time < failed_at]
            snapshot_times = snapshot_times[snapshot_times < failed_at]
            if len(time) < 2:
                raise ValueError(f"{str(path)!r}: {status}; fewer than 2 samples before it to analyse")
        return _summarise(path, run, scene, time, temperature, snapshot_times, metadata.get("engine"), status,
                          starts, seed)


def _summarise(path, run, scene, time, temperature, snapshot_times, engine, status, starts, seed) -> RunSummary:
    """The body of `analyze_run`, reading one snapshot at a time from the open `run`."""
    box, de, t0 = run.box(), scene.rupture_energy, scene.t0
    series, pooled, coordination, state, clusters = SnapshotSeries(), [], None, None, None
    for k, t in enumerate(snapshot_times):
        state = run.snapshot(k)
        clusters = Clusters(box, de).compute(state)
        members = series.add(clusters)
        if not math.isfinite(t0) or t >= t0 * (1 - ON_SCHEDULE):  # the aggregation regime (cut at percolation below)
            keep = ~clusters.percolating
            pooled.append((float(t), clusters.masses[keep], clusters.radius_of_gyration()[keep]))
        if coordination is None and state.temperature() < ASYMPTOTIC_TEMPERATURE * de:
            coordination = Coordination.of(t, members, reached_threshold=True)
    percolation_time = _first(snapshot_times, series.percolating)
    if percolation_time is not None:  # D_f of the aggregates: t0 <= t < t_p (Fig. 9)
        pooled = [p for p in pooled if p[0] < percolation_time]
    fallback = None
    if clusters is not None and not pooled:  # with no snapshot in the regime, the last one
        keep = ~clusters.percolating
        fallback = (clusters.masses[keep], clusters.radius_of_gyration()[keep])
    fractal = PooledFractal(t0, seed).compute([p[1] for p in pooled], [p[2] for p in pooled],
                                              [p[0] for p in pooled], fallback)
    largest = t_int_ratio = None
    if clusters is not None:
        largest = LargestCluster(box.length, starts, np.random.default_rng(seed)).compute(clusters)
        coordination = coordination or Coordination.of(snapshot_times[-1], members, reached_threshold=False)
        t_int, t_gas = series.T_int[-1], state.temperature()  # the paper's T -> T_int at late times (Fig. 5)
        t_int_ratio = t_int / t_gas if t_int is not None and t_gas > 0 else None
    return RunSummary(
        file=str(path), engine=engine, status=status, n_particles=scene.n_particles,
        film=scene["capillary"]["film"], rupture_distance=scene.rupture_distance,
        volume_fraction=scene["system"]["volume_fraction"], T0=scene["system"]["temperature"], rupture_energy=de,
        t0_theory=finite_or_none(t0), time=time, temperature=temperature, snapshot_time=snapshot_times,
        series=series,
        cooling=CoolingFit(scene["system"]["temperature"], de, finite_or_none(t0)).compute(time, temperature),
        growth=GrowthFits(t0).compute(snapshot_times, series.cluster_count, series.largest_cluster_fraction,
                                      percolation_time),
        fractal=fractal, percolation_time=percolation_time,
        reach_across_time=_first(snapshot_times, series.reaches_across), largest=largest,
        largest_cluster_time=float(snapshot_times[-1]) if clusters is not None else None,
        coordination=coordination, T_int_over_T_end=t_int_ratio)


def _first(times, flags) -> float | None:
    """The first of `times` whose flag is set, else None."""
    return next((float(t) for t, flag in zip(times, flags) if flag), None)


def write_report(paths, out_dir: str | Path, starts: int = 100) -> list[RunSummary]:
    """Analyse each run file; write summary.json, summary.md and PNG figures to `out_dir`;
    returns the runs' summaries.

    The folder is made only once every run has been read, and removed again if the
    report fails after that (where this call made it): a failed analysis leaves nothing.
    """
    out = Path(out_dir)
    runs = [analyze_run(p, starts=starts) for p in paths]
    made = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        _write_summary(runs, out)
        return runs
    except BaseException:
        if made:
            shutil.rmtree(out, ignore_errors=True)
        raise


def _write_summary(runs: list[RunSummary], out: Path) -> None:
    records = [run.to_json() for run in runs]
    summary = {"runs": records}
    if len(runs) == 1:
        summary.update(records[0])
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    from .figures import draw_all

    figures = draw_all(runs, out)
    lines = ["# wetmd analysis", ""]
    notes = [(run.name, run.status_note()) for run in runs]
    lines += [f"**{name}: {note}.**" for name, note in notes if note]
    lines += [""] if any(note for _, note in notes) else []
    header = "| run | " + " | ".join(SUMMARY_KEYS) + " |"
    lines += [header, "|" + " --- |" * (len(SUMMARY_KEYS) + 1)]
    for run in runs:
        cells = [run.describe(k) for k in SUMMARY_KEYS]
        lines.append(f"| {run.name} ({run.engine}, {run.film} film, N = {run.n_particles}) | "
                     + " | ".join(cells) + " |")
    lines += ["", f"fractal_dimension_rg: D_f from r_g(m) of the clusters of mass >= {FRACTAL_MIN_MASS} in "
              f"t0 <= t < t_p (before percolation; percolating ones left out), fitted on {BINS_PER_DECADE} bins per "
              "decade of m, "
              "with its 95 % bootstrap interval over snapshots and the clusters within them.",
              "T_int_over_T_end: the internal motion's temperature T_int (every cluster) over the gas temperature "
              "at the last snapshot; the paper's T -> T_int at late times (Fig. 5) reads 1.", ""]
    lines += figures.markdown()
    (out / "summary.md").write_text("\n".join(lines))
