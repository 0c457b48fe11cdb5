"""Both engines through the clustered regime: the reference gas from t = 0 to 3 t0.

    python validation/clustered/reference_gas.py [--n 4000] [--runs DIR]

The reference gas (phi = 1.95 %, thin film, d_c = 1.07, T0 = 45, periodic, seed 1) runs
with the event-driven engine and with the MD at the settings validation/clustered
recommends past t0 (`MD_KEYS`: adaptive stiffness, thin-film shell outside d_c), from the
same initial state to 3 t0 (each run reused when complete, resumed when killed). Reports
T/T0 and bridges per particle at t0, 2 t0 and 3 t0 from each, and the wall times; writes
reference_gas.json and reference_gas.md beside this file and exits 1 unless the MD's
wall time is at most WALL_RATIO_GOAL of the event-driven one.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
MD_KEYS = ["md.adaptive_stiffness=true", "md.thin_shell=outside"]
WALL_RATIO_GOAL = 0.2
TIMES = (1.0, 2.0, 3.0)  # [t0]


def scene_of(n: int, extra=()):
    """The scene `wetmd run --set ...` makes from the default scene."""
    from wetmd.scene import Scene

    return Scene.default().with_overrides([f"system.n_particles={n}", "system.boundaries=periodic", "run.t_end=3",
                                           "run.sample_interval=0.025", *extra])


def at_times(path, scene) -> dict:
    """T/T0 and bridges per particle at TIMES (the nearest sample), and the wall time."""
    from wetmd.io.h5md import RunFile

    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        _, bridges = run.observable("bridge_count")
        wall = float(run.metadata["wall_time"])
    rows = {}
    for time in TIMES:
        k = int(np.argmin(np.abs(t - time * scene.t0)))
        rows[time] = {"T_over_T0": float(temperature[k] / scene["system"]["temperature"]),
                      "bridges_per_particle": float(2.0 * bridges[k] / scene.n_particles)}
    return {"wall_s": wall, "at": rows}


def main(argv=None):
    from wetmd import __version__
    from wetmd.provenance import source_commit
    from wetmd.runner import ensure_run

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4000)
    parser.add_argument("--runs", default="/tmp/accept")
    args = parser.parse_args(argv)
    Path(args.runs).mkdir(parents=True, exist_ok=True)
    results = {}
    for engine, extra in (("ed", ()), ("md", MD_KEYS)):
        scene = scene_of(args.n, extra)
        path = Path(args.runs) / f"{engine}-{args.n}.h5md"
        ensure_run(scene, engine, path)
        results[engine] = at_times(path, scene)
    ratio = results["md"]["wall_s"] / results["ed"]["wall_s"]
    commit = source_commit(HERE)
    report = {"command": "python validation/clustered/reference_gas.py " + " ".join(argv or []), "commit": commit,
              "version": __version__, "scene": scene_of(args.n).to_dict(), "md_keys": MD_KEYS,
              "wall_ratio": ratio, "wall_ratio_goal": WALL_RATIO_GOAL, **results}
    (HERE / "reference_gas.json").write_text(json.dumps(report, indent=1) + "\n")
    lines = [f"# The reference gas to 3 t0 with both engines (N = {args.n}, periodic, seed 1)", "",
             f"commit {commit}, wetmd {__version__}; MD with {', '.join(MD_KEYS)}.", "",
             "| t / t0 | T/T0 event-driven | T/T0 MD | bridges per particle event-driven | MD |",
             "| --- | --- | --- | --- | --- |"]
    for time in TIMES:
        e, m = results["ed"]["at"][time], results["md"]["at"][time]
        lines.append(f"| {time:g} | {e['T_over_T0']:.5f} | {m['T_over_T0']:.5f} | {e['bridges_per_particle']:.3f} | "
                     f"{m['bridges_per_particle']:.3f} |")
    ok = ratio <= WALL_RATIO_GOAL
    lines += ["", f"Wall time: event-driven {results['ed']['wall_s']:.0f} s, MD {results['md']['wall_s']:.0f} s: "
              f"MD / event-driven = {ratio:.3f} (goal <= {WALL_RATIO_GOAL}): {'pass' if ok else 'FAIL'}."]
    (HERE / "reference_gas.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
