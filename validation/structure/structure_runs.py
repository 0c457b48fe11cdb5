"""The structure study's runs: scenes, file names, runs made or reused, continuations.

Every run lies in the run cache (`wetmd.study.runs_folder`, study "structure"), named by
engine, N, phi, film, box and seed; the study's scripts (run.py and its siblings) read
them from there. A run is reused when complete and resumed when killed.
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from wetmd import study

STUDY = "structure"
"""The study's folder in the run cache."""
BOXES = ("walls-z", "periodic")
"""The boxes, the paper's first: elastic walls in z, periodic in x and y; then fully periodic."""
T_END = {0.0195: 5.0, 0.039: 4.0, 0.156: 4.0}
"""Run length [t0] per volume fraction: past the paper's percolation time. At 15.6 % (the
volume fraction of Fig. 13 where the partial clusters' D = 3 is plain) the gas percolates
near 1.2 t0: only the largest cluster's checks apply there."""
LATE_END = {0.0195: 8.0, 0.039: 6.0}
"""[t0]: how far a run that has not percolated by T_END goes on, as a continuation from
its last snapshot (`wetmd.runner.extend_run`), so that every seed has a percolation time
(with walls in z, two of three seeds at N = 4096, 3.9 %, thin, had not wrapped around by 4 t0)."""
END_KEYS = ("fractal_dimension_partial_small", "fractal_dimension_partial_large", "fractal_dimension_box",
            "fractal_dimension_box_large", "box_crossover_length", "partial_clusters", "box_counting", "T_int_over_T_end")
"""The summary keys read at a run's last snapshot: the largest cluster (Figs. 13-16), T_int / T (Fig. 5)."""
SNAPSHOT_SPACING = 0.1
"""[t0] between snapshots: the resolution of the percolation time."""
MD = {"force_law": "well", "adaptive_stiffness": True}
"""The MD keys the study sets (today's defaults: the square well, the adaptive core; named
so that its runs do not follow a later change of them)."""
REFERENCE_GAS = "clustered/reference_gas"
"""The run cache's folder of validation/clustered/reference_gas.py (N = 4000, periodic,
both engines to 3 t0), which the event-driven cross-check continues."""
CROSS_CHECK_START = 3.0
"""[t0]: the end of the reference gas's runs; the cross-check continues both to
T_END[0.0195], the study's run length at that phi."""


def scene_of(n: int, phi: float, film: str, seed: int, boundaries: str = BOXES[0], t_end: float | None = None):
    """The scene of one run: the study's MD keys, a snapshot every SNAPSHOT_SPACING to
    `t_end` [t0] (default T_END of `phi`)."""
    t_end = t_end or T_END[phi]
    return study.scene(system={"n_particles": n, "volume_fraction": phi, "seed": seed, "boundaries": boundaries},
                       capillary={"film": film}, md=MD,
                       run={"t_end": t_end, "sample_interval": 0.02, "snapshots": round(t_end / SNAPSHOT_SPACING) + 1})


def run_path(engine: str, n: int, phi: float, film: str, seed: int, boundaries: str = BOXES[0]) -> Path:
    """The file of one run in the run cache."""
    return study.runs_folder(STUDY) / f"{engine}-n{n}-phi{phi}-{film}-{boundaries}-seed{seed}.h5md"


def continuation_path(path: Path, end: float) -> Path:
    """The file of `path`'s continuation to `end` [t0] (`continued`)."""
    return path.with_name(f"{path.stem}-to{end:g}t0{path.suffix}")


def with_continuation(path: Path, phi: float) -> list[Path]:
    """`path` (a run at volume fraction `phi`) and, where it was made, its continuation to
    LATE_END[phi] (a run that had not wrapped around the box by T_END)."""
    late = continuation_path(path, LATE_END[phi])
    return [path] + ([late] if late.exists() else [])


def continued(path: Path, start: float, end: float) -> Path:
    """`path`'s continuation from its last snapshot at `start` to `end` [t0], a snapshot
    every SNAPSHOT_SPACING (made or reused by `wetmd.runner.extend_run`)."""
    from wetmd.runner import extend_run

    late = continuation_path(path, end)
    snapshots = round((end - start) / SNAPSHOT_SPACING) + 1
    what = extend_run(path, late, [f"run.t_end={end}", f"run.snapshots={snapshots}"])
    print(f"structure: {late.name}: {what}", flush=True)
    return late


def run_one(job, engine: str = "md"):
    """One run of `engine` (`wetmd.study.ensure`) and its `wetmd.analysis` summary, for the
    job (n, phi, film, seed, boundaries). The same scene gives both engines the same seeded
    initial state. Only the MD's runs are continued past T_END (to LATE_END, where one has
    not percolated): the event-driven engine's would cost hours."""
    from wetmd.analysis.run import analyze_run

    n, phi, film, seed, boundaries = job
    path = run_path(engine, n, phi, film, seed, boundaries)
    _, wall = study.ensure(scene_of(n, phi, film, seed, boundaries), engine, path, label="structure")
    summary = analyze_run(path).to_json()  # the study's row: the summary.json record, with its own keys
    summary["wall_s"] = wall
    summary["continued_to_over_t0"] = None
    if summary["percolation_time"] is None and phi in LATE_END and engine == "md":
        late = continued(path, T_END[phi], LATE_END[phi])
        later = analyze_run(late).to_json()
        summary["continuation_wall_s"] = study.wall_time(late)
        summary["continued_to_over_t0"] = LATE_END[phi]
        for key in ("percolation_time", "reach_across_time"):
            summary[key] = summary[key] if summary[key] is not None else later[key]
        # the largest cluster's structure and T_int / T at the continuation's end, as for the runs that percolated
        for key in END_KEYS:
            summary[key] = later.get(key)
        summary["largest_cluster_fraction_continued"] = later["largest_cluster_fraction"][-1]
    return job, summary


def reference_paths(engine: str) -> tuple[Path, Path]:
    """The reference gas's run of `engine` and its continuation to T_END[0.0195]."""
    base = study.runs_folder(REFERENCE_GAS) / f"{engine}-4000.h5md"
    return base, continuation_path(base, T_END[0.0195])


def extend_reference(engine: str) -> str:
    """Continue the reference gas's run of `engine` to T_END[0.0195] (`continued`)."""
    return continued(reference_paths(engine)[0], CROSS_CHECK_START, T_END[0.0195]).name


def dc_scan(values: list[str], n: int, seeds: int, t_end: float, late_end: float, boundaries: str,
            workers: int) -> dict:
    """Per film, the `wetmd.scan.scan` rows (one per value and seed) of
    capillary.rupture_distance over `values` at phi = 1.95 % to `t_end` [t0] (the scan under
    the run cache's "structure/dc_scan-FILM-BOX", its tables and figures copied to
    dc_scan-FILM/ beside this file); the runs whose T is still above the asymptotic
    threshold there continued to `late_end` [t0]."""
    from wetmd.scan import scan

    here = Path(__file__).parent
    rows = {}
    for film in ("thin", "thick"):
        scene = scene_of(n, 0.0195, film, 1, boundaries, t_end=t_end)
        folder = study.runs_folder(f"{STUDY}/dc_scan-{film}-{boundaries}")
        rows[film] = scan(scene, "capillary.rupture_distance", values, folder, engine="md", seeds=seeds,
                          workers=workers)
        study.copy_scan_tables(folder, here / f"dc_scan-{film}")
    cold = [r for film_rows in rows.values() for r in film_rows
            if r["status"] != "failed" and not r.get("coordination_final_reached_threshold")]
    if cold and late_end > t_end:
        with ProcessPoolExecutor(workers) as pool:
            later = pool.map(continued_coordination, [(r["file"], t_end, late_end) for r in cold])
            for r, late in zip(cold, later):
                r["coordination_at_t_end"] = r["coordination_final"]
                r.update(late)
    return rows


def continued_coordination(job) -> dict:
    """A d_c scan run whose T stayed above the asymptotic threshold, continued (`continued`):
    its coordination where T first falls below it, or at the continuation's end, and the
    continuation's mean coordination in the largest cluster per snapshot (with its times [tau])."""
    from wetmd.analysis.run import analyze_run

    path, start, end = job
    summary = analyze_run(continued(Path(path), start, end))
    coordination = summary.coordination
    return {"coordination_final": coordination.mean, "coordination_final_time": coordination.time,
            "coordination_final_reached_threshold": coordination.reached_threshold,
            "continued_to_over_t0": end, "continued_snapshot_time": summary.snapshot_time.tolist(),
            "continued_coordination_mean": summary.series.coordination_mean}


def nan(value) -> float:
    """`value` as a float, NaN for None."""
    return math.nan if value is None else float(value)
