"""How much of a dilute wet gas is free flight, and what skipping it could save.

    python validation/free_flight/run.py [--sizes 100,1000,10000] [--steps 5000]

For the reference scene (phi = 1.95 %, thin film) at t = 0 (T = T0) and at t = t0 / 2
(T ~ T0 / 4, clusters forming), over `--steps` consecutive steps: the fraction of steps in
which no pair interacts (the only steps a global "larger step while no pair is in
contact" could enlarge), the mean fraction of particles that feel a force, and the fraction
with an empty Verlet list (candidates for skipping the force loop). Writes report.json
and report.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from wetmd import __version__
from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.provenance import source_commit
from wetmd.scene import Scene

HERE = Path(__file__).parent


def measure(engine, steps: int) -> dict:
    """Per-step statistics of who interacts, over `steps` steps from the engine's present."""
    free_steps, forced, empty = 0, [], []
    for _ in range(steps):
        engine.step_once()
        force = np.any(engine.f.numpy() != 0, axis=1)
        free_steps += not force.any()
        forced.append(force.mean())
        empty.append(1.0 - engine.n_active / engine.n)  # no neighbour in the list radius, either layout
    return {"steps_without_interaction": free_steps / steps, "particles_with_force": float(np.mean(forced)),
            "particles_with_empty_list": float(np.mean(empty))}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000,10000")
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args(argv)
    rows = []
    for n in [int(x) for x in args.sizes.split(",")]:
        scene = Scene.from_dict({"system": {"n_particles": n}})
        engine = MDEngine(scene, initial_state(scene))
        for label, t in (("t = 0", 0.0), ("t = t0/2", 0.5 * scene.t0)):
            engine.advance_to(t)
            row = {"n": n, "when": label, "T_over_T0": engine.state().temperature() / scene["system"]["temperature"],
                   **measure(engine, args.steps)}
            rows.append(row)
            print(json.dumps(row), flush=True)
    commit = source_commit(HERE)
    (HERE / "report.json").write_text(json.dumps({"command": " ".join(sys.argv), "commit": commit,
                                                  "version": __version__, "rows": rows}, indent=1) + "\n")
    lines = ["# Free flight in the reference gas", "",
             f"Command: `{' '.join(sys.argv)}`; commit {commit}, wetmd {__version__}.", "",
             "| N | when | T / T0 | steps with no interacting pair | particles feeling a force | "
             "particles with an empty list |", "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['n']} | {r['when']} | {r['T_over_T0']:.3f} | {r['steps_without_interaction']:.3g} | "
              f"{r['particles_with_force']:.3g} | {r['particles_with_empty_list']:.3g} |" for r in rows]
    (HERE / "report.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
