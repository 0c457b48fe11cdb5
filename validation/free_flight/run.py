"""How much of a dilute wet gas is free flight, and what skipping it could save.

    python validation/free_flight/run.py [--sizes 100,1000,10000] [--steps 5000]

For the reference scene (phi = 1.95 %, thin film) at t = 0 (T = T0) and at t = t0 / 2
(T ~ T0 / 4, clusters forming), over `--steps` consecutive steps: the fraction of steps in
which no pair interacts (the only steps a global "larger step while no pair is in
contact" could enlarge), the mean fraction of particles that feel a force, and the fraction
with an empty Verlet list (candidates for skipping the force loop). Writes report.json
and report.md; exits 1 unless the two decisions the study backs hold:

* the force loop over the listed particles only is exact: no particle outside the list of
  particles with neighbours feels a force, at any step;
* a global larger step while no pair interacts saves nothing at the package's sizes: at
  N >= 1000 at most MAX_FREE_STEPS of the steps have no interacting pair.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from wetmd import study
from wetmd.initial import initial_state
from wetmd.md import MDEngine

HERE = Path(__file__).parent
MAX_FREE_STEPS = 1e-2
"""Largest fraction of steps with no interacting pair at N >= 1000 for which a global
step switch is not worth its code (it would save at most that fraction of the steps;
measured 3.2e-3 at N = 1000 with the well law, whose bridged pairs inside d_c feel no
force, 2e-4 with the shell law)."""


def measure(engine, steps: int) -> dict:
    """Per-step statistics of who interacts, over `steps` steps from the engine's present."""
    free_steps, forced, empty, unlisted_with_force = 0, [], [], 0
    for _ in range(steps):
        engine.step_once()
        force = np.any(engine._layer.arrays.particles.f.numpy() != 0, axis=1)
        free_steps += not force.any()
        forced.append(force.mean())
        empty.append(1.0 - engine.n_active / engine.n)  # no neighbour in the list radius, either layout
        listed = np.zeros(engine.n, dtype=bool)
        listed[engine._layer.neighbors.rows.active.numpy()[: engine.n_active]] = True
        unlisted_with_force += int(np.count_nonzero(force & ~listed))
    return {"steps_without_interaction": free_steps / steps, "particles_with_force": float(np.mean(forced)),
            "particles_with_empty_list": float(np.mean(empty)),
            "unlisted_particle_steps_with_force": unlisted_with_force}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000,10000")
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args(argv)
    rows = []
    for n in [int(x) for x in args.sizes.split(",")]:
        scene = study.scene(system={"n_particles": n})
        engine = MDEngine(scene, initial_state(scene))
        for label, t in (("t = 0", 0.0), ("t = t0/2", 0.5 * scene.t0)):
            engine.advance_to(t)
            row = {"n": n, "when": label, "T_over_T0": engine.state().temperature() / scene["system"]["temperature"],
                   **measure(engine, args.steps)}
            rows.append(row)
            print(json.dumps(row), flush=True)
    made = study.provenance(__file__, argv)
    failed = [f"N = {r['n']}, {r['when']}: a particle without neighbours feels a force" for r in rows
              if r["unlisted_particle_steps_with_force"]]
    failed += [f"N = {r['n']}, {r['when']}: {r['steps_without_interaction']:.3g} of the steps free (over "
               f"{MAX_FREE_STEPS:g})" for r in rows if r["n"] >= 1000 and r["steps_without_interaction"] > MAX_FREE_STEPS]
    line, status = study.verdict(failed)
    lines = ["# Free flight in the reference gas", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}.", "",
             "| N | when | T / T0 | steps with no interacting pair | particles feeling a force | "
             "particles with an empty list |", "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['n']} | {r['when']} | {r['T_over_T0']:.3f} | {r['steps_without_interaction']:.3g} | "
              f"{r['particles_with_force']:.3g} | {r['particles_with_empty_list']:.3g} |" for r in rows]
    lines += ["", f"Checks: no particle with an empty list feels a force; at N >= 1000 at most {MAX_FREE_STEPS:g} "
                  f"of the steps have no interacting pair. {line}"]
    study.write_report(HERE, "report", {**made, "max_free_steps": MAX_FREE_STEPS, "failed": failed, "rows": rows},
                       lines)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
