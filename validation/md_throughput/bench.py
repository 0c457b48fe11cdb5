"""MD throughput: particle-steps per second, wet against dry, measured side by side.

    python validation/md_throughput/bench.py [--sizes 1000,8000,64000] [--steps 400] [--repeats 3]

Scene: phi = 1.95 %, thin film, walls in z, default dt (contact time / 30: 2 % overlap
at relative speed 10). Variants: wet (dE = 1), dry (dE = 0), and wet with the neighbour
list rebuilt every step (the Verlet list's gain). Each size builds every variant from
the same initial state, compiles it, then alternates timed blocks of steps between
the variants, so all see the same machine load; the median block is reported.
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


VARIANTS = {
    "wet": {},
    "dry": {"capillary": {"rupture_energy": 0.0}},
    # a skin of 0.001 d is crossed in under a step: the grid and list are rebuilt every step
    "wet_rebuild_every_step": {"md": {"skin": 0.001}},
}


def scene_for(n: int, variant: str, precision: str) -> Scene:
    data = {"system": {"n_particles": n}, "run": {"t_unit": "time"}, "md": {"precision": precision}}
    for section, keys in VARIANTS[variant].items():
        data.setdefault(section, {}).update(keys)
    return Scene.from_dict(data)


def measure(sizes, steps, repeats, precision):
    rows = []
    for n in sizes:
        engines = {}
        for variant in VARIANTS:
            scene = scene_for(n, variant, precision)
            engine = MDEngine(scene, initial_state(scene))
            for _ in range(20):  # warm-up: compiled, caches hot
                engine.step_once()
            engines[variant] = engine
        blocks = {variant: [] for variant in VARIANTS}
        for _ in range(repeats):
            for name, engine in engines.items():
                start = time.perf_counter()
                for _ in range(steps):
                    engine.step_once()
                engine.wp.synchronize_device(engine.device)
                blocks[name].append(n * steps / (time.perf_counter() - start))
        row = {"n": n, **{f"{k}_particle_steps_per_s": statistics.median(v) for k, v in blocks.items()}}
        row["wet_over_dry"] = row["wet_particle_steps_per_s"] / row["dry_particle_steps_per_s"]
        row["verlet_list_speedup"] = row["wet_particle_steps_per_s"] / row["wet_rebuild_every_step_particle_steps_per_s"]
        row["wet_steps_per_rebuild"] = engines["wet"].step / max(1, engines["wet"].rebuilds)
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
