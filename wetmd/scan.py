"""Parameter scans on Dask: one simulation per (value, seed), each its own H5MD file.

Runs are tasks on a `dask.distributed` cluster: a `LocalCluster` sized to the machine
by default, or an existing scheduler (``--scheduler tcp://host:8786``; on a SLURM
cluster, start one with dask-jobqueue's ``SLURMCluster`` and pass its address). A run
whose file is already complete is skipped, and one whose worker was killed
continues from its checkpoint, so a killed scan resumes where it stopped; a failed run is reported in the table without losing the others. Each
task also analyses its own run, so the analysis is parallel too.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from .io.h5md import EXTENSION
from .plotting import FigureLog, empty_panel, pyplot
from .records import json_value
from .scene import ENGINES, Scene

COLUMNS = ("value", "seed", "status", "t0_theory", "t0_fit", "coordination_final", "fractal_dimension_rg",
           "percolation_time", "gamma_late", "wall_time_s", "file", "error")


def run_one(scene_toml: str, engine: str, path: str) -> dict:
    """Worker task: run (unless complete) and analyse one scene; never raises."""
    from .analysis.run import analyze_run
    from .io.h5md import RunFile
    from .runner import ensure_run

    try:
        scene = Scene.from_toml(scene_toml)
        status = ensure_run(scene, engine, path)
        summary = analyze_run(path, starts=20)
        with RunFile(path) as run:
            wall = float(run.metadata.get("wall_time", float("nan")))
        head, coordination = summary.headline(), summary.coordination
        return {"status": status, "wall_time_s": wall,
                **{key: head.get(key) for key in ("t0_theory", "t0_fit", "coordination_final", "fractal_dimension_rg",
                                                  "percolation_time", "gamma_late")},
                "coordination_final_time": coordination.time if coordination else None,
                "coordination_final_reached_threshold": coordination.reached_threshold if coordination else None,
                "snapshot_time": summary.snapshot_time.tolist(), "coordination_mean": summary.series.coordination_mean}
    except Exception as err:  # a failed run is a row of the table, not the end of the scan
        return {"status": "failed", "error": f"{type(err).__name__}: {err}"}


def scan(scene: Scene, param: str, values: list[str], out_dir: str | Path, engine: str = ENGINES[0], seeds: int = 1,
         scheduler: str | None = None, workers: int | None = None, announce=print) -> list[dict]:
    """Run the scan and write scan.csv, scan.md, scan.json and figures to `out_dir`."""
    from dask.distributed import Client, LocalCluster, as_completed

    if not values:
        raise ValueError("--values: give at least one value")
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    jobs = []
    for value in values:
        for k in range(seeds):
            seed = scene["system"]["seed"] + k
            variant = scene.with_overrides([f"{param}={value}", f"system.seed={seed}"])
            path = out / "runs" / f"{param.replace('.', '_')}={value}-seed{seed}-{engine}{EXTENSION}"
            jobs.append({"value": value, "seed": seed, "scene": variant.to_toml(), "file": str(path)})
    if scheduler:
        client, cluster = Client(scheduler), None
    else:
        n = workers or max(1, min(len(jobs), os.cpu_count() or 1))
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
    try:
        futures = {client.submit(run_one, job["scene"], engine, job["file"], pure=False): job for job in jobs}
        rows = []
        for future in as_completed(futures):
            job = futures[future]
            row = {"value": _number(job["value"]), "seed": job["seed"], "file": job["file"], **future.result()}
            rows.append(row)
            if announce:
                announce(f"wetmd scan: {param} = {job['value']} seed {job['seed']}: {row['status']}"
                         + (f" ({row['error']})" if row.get("error") else ""))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    rows.sort(key=lambda r: (isinstance(r["value"], str), r["value"], r["seed"]))
    _write_tables(out, param, rows)
    _figures(out, param, rows, scene)
    return rows


def _number(text: str) -> int | float | str:
    """A scanned value as it goes into scan.json: an int or float where it reads as one."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _is_number(text) -> bool:
    try:
        float(text)
        return True
    except (TypeError, ValueError):
        return False


def _write_tables(out: Path, param: str, rows: list[dict]) -> None:
    with open(out / "scan.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    lines = [f"# Scan of {param}", "", "| " + " | ".join(COLUMNS[:-2]) + " |", "|" + " --- |" * (len(COLUMNS) - 2)]
    for row in rows:
        cells = [row.get(c) for c in COLUMNS[:-2]]
        lines.append("| " + " | ".join("-" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)
                                       for v in cells) + " |")
    failed = [r for r in rows if r["status"] == "failed"]
    if failed:
        lines += ["", "Failed runs:", ""] + [f"- {r['value']} seed {r['seed']}: {r['error']}" for r in failed]
    lines += ["", "![scan](scan.png)", "", "![coordination against time](coordination_time.png)", ""]
    (out / "scan.md").write_text("\n".join(lines))
    (out / "scan.json").write_text(json.dumps(rows, indent=1, default=json_value) + "\n")


def _figures(out: Path, param: str, rows: list[dict], scene: Scene) -> None:
    plt = pyplot()
    log = FigureLog(out)
    good = [r for r in rows if r["status"] != "failed" and _is_number(r["value"])]
    x = np.array([float(r["value"]) for r in good])

    def column(key):
        return np.array([np.nan if r.get(key) is None else float(r[key]) for r in good])

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    axes[0].plot(x, column("t0_fit"), "o", label="fitted")
    axes[0].plot(x, column("t0_theory"), "k_", ms=14, label="theory")
    axes[0].set_ylabel(r"$t_0$ [$\tau$]")
    axes[0].legend(fontsize=8)
    reached = np.array([bool(r.get("coordination_final_reached_threshold")) for r in good], dtype=bool)
    final = column("coordination_final")
    axes[1].plot(x[reached], final[reached], "o", label="T below 0.06 dE")
    axes[1].plot(x[~reached], final[~reached], "o", mfc="none", label="last snapshot (T still above)")
    if param == "capillary.rupture_distance" and scene["capillary"]["film"] == "thin":
        axes[1].axhline(6, color="k", lw=0.5, ls="--", label="6: the isostatic limit as d_c -> d")
    axes[1].set_ylabel("coordination, largest cluster")
    axes[1].legend(fontsize=7)
    d_f = column("fractal_dimension_rg")
    if np.isfinite(d_f).any():
        axes[2].plot(x, d_f, "o")
    else:
        empty_panel(axes[2], "D_f not fitted in any run:\ntoo few clusters of mass >= 10")
    axes[2].set_ylabel(r"$D_f$ from $r_g(m)$")
    for ax in axes:
        ax.set_xlabel(param)
    log.save(fig, "scan.png", f"t0 (fitted and theory), the coordination of the largest cluster (filled: taken "
             f"once T < 0.06 dE; open: at the last snapshot) and the fractal dimension against {param}")

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for r in good:
        if r.get("snapshot_time") and r.get("t0_theory"):
            t = np.asarray(r["snapshot_time"]) / r["t0_theory"]
            ax.plot(t, r["coordination_mean"], "o-", ms=3, label=f"{r['value']} (seed {r['seed']})")
    ax.set_xlabel(r"$t/t_0$")
    ax.set_ylabel("mean coordination, largest cluster")
    ax.legend(fontsize=7)
    log.save(fig, "coordination_time.png", "Coordination against time")
