"""Long stress runs of the MD: elastic energy drift over 10^6 steps (float32, float64) and
bound dimers that must not rupture spuriously (each force law).

    python validation/stress/run.py drift [--steps 1000000] [--n 1000]
    python validation/stress/run.py dimers [--steps 1000000]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.scene import Scene
from wetmd.state import State

HERE = Path(__file__).parent


def drift(steps: int, n: int) -> dict:
    out = {}
    for precision in ("float64", "float32"):
        scene = Scene.from_dict({"system": {"n_particles": n}, "capillary": {"rupture_energy": 0.0},
                                 "run": {"t_unit": "time"}, "md": {"precision": precision}})
        state = initial_state(scene)
        engine = MDEngine(scene, state)
        e0 = state.kinetic_energy()
        series = []
        for k in range(1, 11):
            engine.advance_to(k * steps / 10 * scene.dt)
            obs = engine.observables()
            series.append((engine.step, (obs["kinetic_energy"] + obs["potential_energy"]) / e0 - 1))
            print(precision, series[-1], flush=True)
        out[precision] = {"steps": engine.step, "relative_energy_error": series, "wall_s": engine.wall_time,
                          "max_abs": float(np.max(np.abs([e for _, e in series])))}
    return out


def dimers(steps: int) -> dict:
    out = {}
    for law in ("shell", "constant", "willett"):
        scene = Scene.from_dict({"system": {"n_particles": 2, "volume_fraction": 0.0005, "boundaries": "periodic"},
                                 "run": {"t_unit": "time"}, "md": {"force_law": law}})
        c = scene.box_length / 2
        speed = 1.5  # mu v^2 / 2 = 0.5625 dE: bound
        state = State(np.array([[c - 0.505, c, c], [c + 0.505, c, c]]),
                      np.array([[speed / 2, 0, 0], [-speed / 2, 0, 0]]), scene.box_length)
        engine = MDEngine(scene, state)
        e0 = state.kinetic_energy()
        deviations, ruptures = [], 0
        for k in range(1, 21):
            engine.advance_to(k * steps / 20 * scene.dt)
            obs = engine.observables()
            deviations.append(obs["kinetic_energy"] + obs["potential_energy"] - e0)
            ruptures = obs["rupture_count"]
        out[law] = {"steps": engine.step, "time": engine.time, "ruptures": ruptures,
                    "max_energy_deviation_dE": float(np.max(np.abs(deviations))),
                    "final_energy_deviation_dE": float(deviations[-1]), "wall_s": engine.wall_time}
        print(law, out[law], flush=True)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", choices=["drift", "dimers"])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--n", type=int, default=1000)
    args = parser.parse_args(argv)
    result = drift(args.steps, args.n) if args.study == "drift" else dimers(args.steps)
    (HERE / f"{args.study}.json").write_text(json.dumps({"command": " ".join(sys.argv), **result}, indent=1) + "\n")


if __name__ == "__main__":
    main()
