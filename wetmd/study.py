"""What every validation study shares: where its runs live, where a result came from, the
reports it writes, seed statistics and its verdict.

A study (a script under ``validation/``) builds its scenes (`scene`), makes or reuses its
runs in the run cache (`runs_folder`, `ensure`), combines seeds (`seed_interval`,
`paired_difference`), writes its report with its provenance (`provenance`,
`write_report`) and exits with its verdict (`verdict`): 0 when every check passed, 1
when one failed.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np

from .plotting import pyplot  # noqa: F401  (the studies' figures: matplotlib on the file-only backend)
from .records import json_value

RUN_CACHE_ENV = "WETMD_RUN_CACHE"
"""The environment variable that moves the run cache (default ``~/.cache/wetmd/runs``)."""


def runs_folder(study: str) -> Path:
    """The study's folder in the project's run cache, made if missing: runs made there
    are reused by the study's next invocation and by the studies that read them."""
    root = Path(os.environ.get(RUN_CACHE_ENV, Path.home() / ".cache" / "wetmd" / "runs"))
    folder = root / study
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def source_commit(folder: str | Path) -> str:
    """The short hash of HEAD of the git checkout holding `folder` ('' outside one)."""
    return subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True).stdout.strip()


def provenance(script: str | Path, argv: list[str] | None = None) -> dict:
    """Where a report came from: the command (`script`, relative to the working folder
    where it lies below it, and its arguments: `argv`, or the process's), the commit of the
    checkout holding `script` and the package version."""
    from wetmd import __version__

    script = Path(script).resolve()
    shown = script.relative_to(Path.cwd()) if script.is_relative_to(Path.cwd()) else script
    arguments = sys.argv[1:] if argv is None else list(argv)
    return {"command": shlex.join(["python", str(shown), *arguments]), "commit": source_commit(script.parent),
            "version": __version__}


def scene(**sections):
    """A study's scene: the default scene with `sections` (``system={...}, run={...}``)."""
    from wetmd.scene import Scene

    return Scene.from_dict(sections)


def write_report(folder: str | Path, stem: str, report, lines: list[str], figures: dict | None = None) -> None:
    """A study's outputs in `folder`: `report` (a dict or list) as ``stem.json``, the table
    `lines` as ``stem.md`` (also printed) and each of `figures` (file name -> matplotlib
    figure)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{stem}.json").write_text(json.dumps(report, indent=1, default=json_value) + "\n")
    (folder / f"{stem}.md").write_text("\n".join(lines) + "\n")
    for name, figure in (figures or {}).items():
        figure.savefig(folder / name, dpi=110)
    print("\n".join(lines), flush=True)


def ensure(scene, engine: str, path: str | Path, state=None, label: str = "study") -> tuple[str, float]:
    """Make or reuse one run (`wetmd.runner.ensure_run`: reused when complete, resumed when
    killed, a stored stop raised again) and return what was done and the run's own wall
    time [s]. A failure is printed with its traceback under `label` (a worker process's
    error would otherwise lose it) and raised again."""
    from wetmd.runner import ensure_run

    path = Path(path)
    try:
        what = ensure_run(scene, engine, path, state)
    except Exception:
        print(f"{label}: {path.name} failed:\n{traceback.format_exc()}", flush=True)
        raise
    wall = wall_time(path)
    print(f"{label}: {path.name}: {what} (run wall {wall:.0f} s)", flush=True)
    return what, wall


def wall_time(path: str | Path) -> float:
    """The wall time [s] a run file records (every part of a resumed run together)."""
    from wetmd.io.h5md import RunFile

    with RunFile(path) as run:
        return float(run.metadata["wall_time"])


def snapshot_near(run, time_t0: float):
    """The snapshot of the open run file `run` nearest `time_t0` [t0 of its scene]."""
    return run.snapshot(int(np.argmin(np.abs(run.snapshot_times() / run.scene.t0 - time_t0))))


REPLICA_PERTURBATION = 1e-9
"""The relative size of a replica's velocity perturbation (`replica_of`): a few collision
times later the replicas of one state are independent trajectories."""


def replica_of(state, seed: int, replica: int):
    """`state` (changed in place, and returned) as replica `replica` of seed `seed`: its
    velocities multiplied by 1 + REPLICA_PERTURBATION xi (xi standard normal, drawn from
    1000 seed + replica); replica 0 unperturbed."""
    noise = np.random.default_rng(1000 * seed + replica).normal(size=state.velocities.shape)
    state.velocities = state.velocities * (1.0 + REPLICA_PERTURBATION * noise * (replica > 0))
    return state


def wrap_around_times(path: str | Path) -> list:
    """[wrap-around time, reach-across time] of the run `path` [t0] (None: not by its end),
    from its analysis (`wetmd.analysis.run.analyze_run`)."""
    from wetmd.analysis.run import analyze_run

    summary = analyze_run(path)
    t0 = summary.t0_theory
    return [time / t0 if time is not None else None for time in (summary.percolation_time,
                                                                 summary.reach_across_time)]


def fraction_before(times: list, reference) -> float:
    """The fraction of `times` before `reference`, ties counted half; None (no wrap-around
    by the run's end) is later than any time."""
    def key(v):
        return math.inf if v is None else v

    return float(np.mean([1.0 if key(t) < key(reference) else 0.5 if key(t) == key(reference) else 0.0
                          for t in times]))


def seed_interval(values, own_interval=None, level: float = 0.95) -> tuple[float, list[float]]:
    """(mean, `level` interval) over seeds of the finite `values`: Student's t for two or
    more; for one, `own_interval` (the run's own) where given, else NaN bounds."""
    from scipy.stats import t as student

    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return math.nan, [math.nan, math.nan]
    if len(v) == 1:
        return float(v[0]), list(own_interval) if own_interval is not None else [math.nan, math.nan]
    half = student.ppf(0.5 + level / 2, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v))
    return float(v.mean()), [float(v.mean() - half), float(v.mean() + half)]


def standard_error(values) -> float:
    """The standard error of the mean of `values` over seeds (NaN for fewer than two)."""
    v = np.asarray(values, dtype=float)
    return float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan


def paired_difference(ours, reference, relative: bool = True) -> dict:
    """Seed-paired differences of `ours` from `reference` (same initial states): the mean of
    ours / reference - 1 (or of ours - reference) with its standard error, and the
    reference's own seed noise (its standard error, relative where `relative`)."""
    ours, reference = np.asarray(ours, dtype=float), np.asarray(reference, dtype=float)
    diff = ours / reference - 1.0 if relative else ours - reference
    noise = standard_error(reference) / (abs(reference.mean()) if relative else 1.0)
    return {"ours": float(ours.mean()), "reference": float(reference.mean()), "difference": float(diff.mean()),
            "paired_se": standard_error(diff), "reference_noise": float(noise)}


def listed(parser, flag: str, text: str, allowed) -> list[str]:
    """The comma-separated names `text` of option `flag`, each one of `allowed`, or the
    command line's error naming them (`parser`: the script's argparse parser)."""
    names = text.split(",")
    unknown = [name for name in names if name not in allowed]
    if unknown:
        parser.error(f"{flag} {text!r}: {', '.join(unknown)} not among {', '.join(map(str, allowed))}")
    return names


def verdict(failed: list[str], scope: str = "") -> tuple[str, int]:
    """The report's closing line and the script's exit status: 0 when nothing in `failed`
    (the names of the failed checks), 1 otherwise; `scope` says where the checks apply
    (e.g. " at N = 32768")."""
    if failed:
        return f"Failed{scope}: {', '.join(failed)}.", 1
    return f"Every check passed{scope}.", 0


SCAN_RUN = {"sample_interval": 0.01, "snapshots": 9}
"""The run section of a scan study's scene beside its t_end: a sample every 0.01 t0, nine
snapshots."""
SCAN_T0_TOLERANCE = 0.02
"""Allowed |t0_fit / t0_theory - 1| of a scan study's runs (their statistical error at
N >= 1000: under 1 %)."""
SCAN_TABLES = ("scan.md", "scan.csv", "scan.json", "scan.png", "coordination_time.png")
"""What `wetmd.scan.scan` writes beside its runs, copied into a study's report folder."""


def copy_scan_tables(folder: str | Path, target: str | Path) -> None:
    """The SCAN_TABLES a scan wrote in `folder`, copied into `target` (made if missing)."""
    import shutil

    target = Path(target)
    target.mkdir(parents=True, exist_ok=True)
    for name in SCAN_TABLES:
        if (Path(folder) / name).exists():
            shutil.copy(Path(folder) / name, target / name)


def scan_parser(doc: str, n: int, t_end: float, values_flag: str, values: str):
    """The command line of a scan study (`doc`: its module docstring): --n, --t-end [t0],
    `values_flag` (the scanned values, default `values`) and --workers."""
    import argparse

    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--n", type=int, default=n)
    parser.add_argument("--t-end", type=float, default=t_end)
    parser.add_argument(values_flag, default=values)
    parser.add_argument("--workers", type=int, default=2)
    return parser


def scan_study(scene, key: str, values: list[str], study: str, target: str | Path,
               tolerance: float = SCAN_T0_TOLERANCE, analysis: str = "analysis", engine: str = "ed",
               workers: int = 2, **meta) -> list[str]:
    """A scan of `key` over `values` (`wetmd.scan.scan`, runs in the run cache under
    `study`), its tables copied to `target`, its runs analysed together into `target /
    analysis` (`wetmd analyze`'s report), and its t0 check (`t0_failures`). Writes
    ``provenance.json`` (the scene, `meta`, the failures) in `target`; returns the
    failures."""
    from wetmd.analysis.run import write_report as analyze
    from wetmd.scan import scan

    folder = runs_folder(study)
    rows = scan(scene, key, values, folder, engine=engine, workers=workers)
    target = Path(target)
    copy_scan_tables(folder, target)
    analyze([r["file"] for r in rows if r["status"] != "failed"], target / analysis, starts=50)
    failed = t0_failures(rows, tolerance, key)
    (target / "provenance.json").write_text(json.dumps(
        {**meta, "scene": scene.to_dict(), "t0_tolerance": tolerance, "failed": failed}, indent=1) + "\n")
    return failed


def t0_failures(rows: list[dict], tolerance: float, label: str) -> list[str]:
    """The scan rows (`wetmd.scan.scan`) whose run failed or whose fitted t0 is off the
    theory's by more than `tolerance` (relative), each row's verdict printed."""
    failed = []
    for row in rows:
        name = f"{label} = {row['value']}"
        if row["status"] == "failed" or row.get("t0_fit") is None:
            print(f"{name}: FAIL (run {row['status']}: {row.get('error', 't0 not fitted')})")
            failed.append(name)
            continue
        deviation = row["t0_fit"] / row["t0_theory"] - 1
        ok = abs(deviation) <= tolerance
        print(f"{name}: t0 fitted {row['t0_fit']:.4g}, theory {row['t0_theory']:.4g}, {deviation:+.2%} "
              f"(tolerance {tolerance:.0%}): {'pass' if ok else 'FAIL'}")
        if not ok:
            failed.append(name)
    return failed
