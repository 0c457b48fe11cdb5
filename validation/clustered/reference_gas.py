"""Both engines through the clustered regime: the reference gas from t = 0 to 3 t0.

    python validation/clustered/reference_gas.py [--n 4000]

The reference gas (phi = 1.95 %, thin film, d_c = 1.07, T0 = 45, periodic, seed 1) runs
with the event-driven engine and with the MD at its defaults, the law named (`MD_KEYS`:
the square well; the report of 2026-12-15 ran the former shell law), from the
same initial state to 3 t0 (each run in the run cache, `wetmd.study.runs_folder`, study
"clustered/reference_gas", where validation/structure reads it; reused when complete,
resumed when killed). Reports
T/T0 and bridges per particle at t0, 2 t0 and 3 t0 from each, and the wall times; writes
reference_gas.json and reference_gas.md beside this file and exits 1 unless the MD's
wall time is at most WALL_RATIO_GOAL of the event-driven one.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from wetmd import study

HERE = Path(__file__).parent
STUDY = "clustered/reference_gas"
"""The runs' folder in the run cache (validation/structure continues them)."""
MD_KEYS = ["md.force_law=well"]
"""Named, so that a later change of the default does not change what a rerun measures."""
WALL_RATIO_GOAL = 0.2
TIMES = (1.0, 2.0, 3.0)  # [t0]


def scene_of(n: int, extra=()):
    """The scene `wetmd run --set ...` makes from the default scene."""
    from wetmd.scene import Scene

    return Scene.default().with_overrides([f"system.n_particles={n}", "system.boundaries=periodic", "run.t_end=3",
                                           "run.sample_interval=0.025", *extra])


def run_path(engine: str, n: int) -> Path:
    """The reference gas's run of `engine` at `n` particles in the run cache."""
    return study.runs_folder(STUDY) / f"{engine}-{n}.h5md"


def at_times(path, scene) -> dict:
    """T/T0 and bridges per particle at TIMES (the nearest sample)."""
    from wetmd.io.h5md import RunFile

    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        _, bridges = run.observable("bridge_count")
    rows = {}
    for time in TIMES:
        k = int(np.argmin(np.abs(t - time * scene.t0)))
        rows[time] = {"T_over_T0": float(temperature[k] / scene["system"]["temperature"]),
                      "bridges_per_particle": float(2.0 * bridges[k] / scene.n_particles)}
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4000)
    args = parser.parse_args(argv)
    results = {}
    for engine, extra in (("ed", ()), ("md", MD_KEYS)):
        scene = scene_of(args.n, extra)
        path = run_path(engine, args.n)
        _, wall = study.ensure(scene, engine, path, label="reference_gas")
        results[engine] = {"wall_s": wall, "at": at_times(path, scene)}
    ratio = results["md"]["wall_s"] / results["ed"]["wall_s"]
    made = study.provenance(__file__, argv)
    report = {**made, "scene": scene_of(args.n).to_dict(), "md_keys": MD_KEYS,
              "wall_ratio": ratio, "wall_ratio_goal": WALL_RATIO_GOAL, **results}
    lines = [f"# The reference gas to 3 t0 with both engines (N = {args.n}, periodic, seed 1)", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}; MD with {', '.join(MD_KEYS)}.",
             "",
             "| t / t0 | T/T0 event-driven | T/T0 MD | bridges per particle event-driven | MD |",
             "| --- | --- | --- | --- | --- |"]
    for time in TIMES:
        e, m = results["ed"]["at"][time], results["md"]["at"][time]
        lines.append(f"| {time:g} | {e['T_over_T0']:.5f} | {m['T_over_T0']:.5f} | {e['bridges_per_particle']:.3f} | "
                     f"{m['bridges_per_particle']:.3f} |")
    line, status = study.verdict([] if ratio <= WALL_RATIO_GOAL else ["wall-time ratio"])
    lines += ["", f"Wall time: event-driven {results['ed']['wall_s']:.0f} s, MD {results['md']['wall_s']:.0f} s: "
              f"MD / event-driven = {ratio:.3f} (goal <= {WALL_RATIO_GOAL}). {line}"]
    study.write_report(HERE, "reference_gas", report, lines)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
