"""Particle-steps per second of two commits side by side, alternating runs.

    python validation/md_throughput/compare_commits.py REV_OLD REV_NEW [--sizes 1000,10000,100000]
        [--variants wet,dry] [--repeats 2] [--particle-steps 1e7] [--clustered] [--per-time]

Each revision is checked out into a temporary git worktree; for every size, variant and
repeat one process per revision times the same scene through ``advance_to``, the path a
run takes (median of three blocks after a warm-up), the two revisions alternating so
that they share the machine's load. With ``--clustered`` both start from the clustered
reference gas at 1.5 t0 (made by this checkout's `wetmd.clustered`, tiled to the nearest
1024 k^3, handed to both as a state file, so an old revision without that module runs
it too). Prints one line per measurement and a table of new / old ratios (median over
repeats). With ``--per-time`` the measure is simulated time per wall second, each
revision at the core stiffness a run from that state takes (an old revision's
``adapt`` at the state's temperature, as its run loop did at the first sample; a newer
one's own start level): the time to a result, where the adaptive core's step differs
between the revisions.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TIMER = """
import statistics, sys, time
from wetmd.bench import variant_scene
from wetmd.initial import initial_state
from wetmd.md import MDEngine
import numpy as np
from wetmd.state import State
n, variant, particle_steps = int(sys.argv[1]), sys.argv[2], float(sys.argv[3])
scene = variant_scene(n, variant)
state = initial_state(scene)
if sys.argv[4]:  # a clustered state: periodic, its bridges kept where the variant is wet
    saved = np.load(sys.argv[4])
    scene = scene.replace(system={"boundaries": "periodic"})
    bridges = saved["bridges"] if scene.rupture_energy > 0 else np.zeros((0, 2), dtype=np.int64)
    state = State(saved["positions"], saved["velocities"], scene.box_length, bridges=bridges)
per_time = len(sys.argv) > 5 and sys.argv[5] == "time"
engine = MDEngine(scene, state)
if per_time and hasattr(engine, "adapt"):  # a revision that set the core's level at the first sample
    engine.adapt(state.temperature())
steps = max(10, round(particle_steps / n))
span = steps * MDEngine(scene, state).dt  # the same simulated time for both revisions: that of the T0 step
engine.advance_to(engine.time + max(steps, 320) * engine.dt)  # warm-up, past the eager start, graph captured
rates = []
for _ in range(3):
    start = time.perf_counter()
    if per_time:
        before = engine.time
        engine.advance_to(engine.time + span * 4)
        rates.append((engine.time - before) / (time.perf_counter() - start))
    else:
        engine.advance_to(engine.time + steps * engine.dt)  # the path a run takes
        rates.append(n * steps / (time.perf_counter() - start))
print(statistics.median(rates))
"""


def checkout(rev: str, folder: Path) -> Path:
    """A worktree of `rev`, importable as `wetmd` (kernels/ linked where the install maps it)."""
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(folder), rev], check=True)
    (folder / "wetmd" / "kernels").symlink_to(folder / "kernels")
    return folder


def rate(tree: Path, n: int, variant: str, particle_steps: float, state_file: str | None = None,
         per_time: bool = False) -> float:
    extra = [state_file or "", "time" if per_time else "steps"]
    out = subprocess.run([sys.executable, "-c", TIMER, str(n), variant, str(particle_steps), *extra],
                         cwd=tempfile.gettempdir(),
                         env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}, capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(f"{tree}: {out.stderr.strip().splitlines()[-1]}")
    return float(out.stdout.split()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--sizes", default="1000,10000,100000")
    parser.add_argument("--variants", default="wet,dry")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--particle-steps", type=float, default=1e7)
    parser.add_argument("--clustered", action="store_true", help="time the clustered reference gas at 1.5 t0")
    parser.add_argument("--per-time", action="store_true",
                        help="simulated time per second, each revision at a run's core stiffness")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        trees = {rev: checkout(rev, Path(tmp) / f"tree{k}") for k, rev in enumerate((args.old, args.new))}
        try:
            ratios = {}
            for n in [int(x) for x in args.sizes.split(",")]:
                state_file = None
                if args.clustered:
                    from wetmd.clustered import clustered, clustered_size

                    n = clustered_size(n)
                    _, state = clustered(n)
                    state_file = str(Path(tmp) / f"clustered-{n}.npz")
                    np.savez(state_file, positions=state.positions, velocities=state.velocities, bridges=state.bridges)
                for variant in args.variants.split(","):
                    pairs = []
                    for _ in range(args.repeats):
                        old, new = (rate(trees[rev], n, variant, args.particle_steps, state_file, args.per_time)
                                    for rev in (args.old, args.new))
                        pairs.append(new / old)
                        unit = "tau/s" if args.per_time else "particle-steps/s"
                        scale = 1.0 if args.per_time else 1e6
                        print(f"N = {n} {variant}: {args.old} {old / scale:.4g}, {args.new} {new / scale:.4g} "
                              f"{unit}" + ("" if args.per_time else " (x1e6)"), flush=True)
                    ratios[(n, variant)] = statistics.median(pairs)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    print(f"\n| N | variant | {args.new} / {args.old} |\n| --- | --- | --- |")
    for (n, variant), ratio in ratios.items():
        print(f"| {n} | {variant} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
