"""MD throughput: particle-steps per second, wet against dry, measured side by side.

    python validation/md_throughput/bench.py [--sizes 1000,8000,64000] [--steps 400] [--repeats 3]

Scene: phi = 1.95 %, thin film, walls in z, default dt (contact time / 30: 2 % overlap
at relative speed 10). Each size builds both engines from the same initial state,
compiles them, then alternates timed blocks of steps (wet, dry, wet, dry, ...), so
both see the same machine load; the median block is reported.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.scene import Scene


def scene_for(n: int, wet: bool, precision: str) -> Scene:
    capillary = {} if wet else {"rupture_energy": 0.0}
    return Scene.from_dict({
        "system": {"n_particles": n}, "capillary": capillary, "run": {"t_unit": "time"},
        "md": {"precision": precision},
    })


def measure(sizes, steps, repeats, precision):
    rows = []
    for n in sizes:
        engines = {}
        for wet in (True, False):
            scene = scene_for(n, wet, precision)
            engine = MDEngine(scene, initial_state(scene))
            for _ in range(20):  # warm-up: compiled, caches hot
                engine.step_once()
            engines["wet" if wet else "dry"] = engine
        blocks = {"wet": [], "dry": []}
        for _ in range(repeats):
            for name, engine in engines.items():
                start = time.perf_counter()
                for _ in range(steps):
                    engine.step_once()
                engine.wp.synchronize_device(engine.device)
                blocks[name].append(n * steps / (time.perf_counter() - start))
        row = {"n": n, **{f"{k}_particle_steps_per_s": statistics.median(v) for k, v in blocks.items()}}
        row["wet_over_dry"] = row["wet_particle_steps_per_s"] / row["dry_particle_steps_per_s"]
        row["wet_rebuild_interval"] = engines["wet"].step / max(1, engines["wet"].rebuilds)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1000,8000,64000")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--precision", default="float64", choices=["float64", "float32"])
    parser.add_argument("--out", default=str(Path(__file__).parent / "report.json"))
    args = parser.parse_args(argv)
    rows = measure([int(s) for s in args.sizes.split(",")], args.steps, args.repeats, args.precision)
    Path(args.out).write_text(json.dumps({"command": " ".join(sys.argv), "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
