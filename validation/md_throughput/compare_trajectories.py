"""Whether two commits give the same MD trajectories, bit for bit.

    python validation/md_throughput/compare_trajectories.py REV_OLD REV_NEW [--n 400] [--steps 3000]

Each revision is checked out into a temporary git worktree (`compare_commits.checkout`);
one process per revision and case runs the same scene from the same initial state with
captured graphs, synchronising (list rebuilt, particles reordered) twice on the way as the
run loop does at samples, and saves positions, velocities, images, bridges and the rupture
count. The cases: every bridge law in both films, a dry gas, the periodic box and float32
with the default law, a cold gas (T0 = 2 dE) whose bridges form a network at
once, many events per step, in both films, and the paper's dilute gas (phi = 1.95 %, four
particles in five without neighbours) with the well law, the shell law and dry. Prints one line per case and
exits 1 if any differs. For a refactor that leaves the physics alone.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from compare_commits import ROOT, checkout

RUNNER = """
import sys
import numpy as np
from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.scene import Scene
n, steps, out, overrides = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], eval(sys.argv[4])
scene = Scene.default()
sections = {"system": {"n_particles": n, "volume_fraction": 0.2}}
for key, value in overrides.items():
    section, name = key.split(".")
    sections.setdefault(section, {})[name] = value
scene = scene.replace(**sections)
engine = MDEngine(scene, initial_state(scene))
for _ in range(3):
    engine.advance_to(engine.time + steps // 3 * engine.dt)
    engine.synchronize()
state = engine.state()
np.savez(out, positions=state.positions, velocities=state.velocities, images=state.images,
         bridges=state.bridges, ruptures=state.ruptures, step=state.step)
"""

LAWS = ("well", "shell", "constant", "willett", "rabinovich")
CASES = {
    **{f"{law} {film}": {"md.force_law": law, "capillary.film": film} for law in LAWS for film in ("thin", "thick")},
    "dry": {"capillary.rupture_energy": 0.0, "run.t_unit": "time"},
    "well periodic": {"system.boundaries": "periodic"},
    "well float32": {"md.precision": "float32"},
    "well cold": {"system.temperature": 2.0},  # T0 = 2 dE: a bridged network at once, many events per step
    "well cold thick": {"system.temperature": 2.0, "capillary.film": "thick"},
    **{f"{name} dilute": {**overrides, "system.volume_fraction": 0.0195} for name, overrides in (
        ("well", {}), ("shell", {"md.force_law": "shell"}),
        ("dry", {"capillary.rupture_energy": 0.0, "run.t_unit": "time"}))},  # most particles without neighbours
}


def run(tree: Path, n: int, steps: int, overrides: dict, out: Path) -> dict:
    done = subprocess.run([sys.executable, "-c", RUNNER, str(n), str(steps), str(out), repr(overrides)],
                          cwd=tempfile.gettempdir(), env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"},
                          capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"{tree}: {done.stderr.strip().splitlines()[-1]}")
    with np.load(out) as saved:
        return dict(saved)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--n", type=int, default=400, help="particles (phi = 0.2, the dilute cases 0.0195)")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--cases", default=",".join(CASES), help="a comma-separated subset of: " + ", ".join(CASES))
    args = parser.parse_args(argv)
    differ = []
    with tempfile.TemporaryDirectory() as tmp:
        trees = [checkout(rev, Path(tmp) / f"tree{k}") for k, rev in enumerate((args.old, args.new))]
        try:
            for name in args.cases.split(","):
                overrides = CASES[name]
                old, new = (run(tree, args.n, args.steps, overrides, Path(tmp) / f"{name}-{k}.npz".replace(" ", "-"))
                            for k, tree in enumerate(trees))
                same = all(np.array_equal(old[key], new[key]) for key in old)
                print(f"{name}: {'same' if same else 'DIFFER'} (step {int(new['step'])}, "
                      f"{len(new['bridges'])} bridges, {int(new['ruptures'])} ruptures)", flush=True)
                if not same:
                    differ.append(name)
        finally:
            for tree in trees:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    print("all bit for bit" if not differ else f"differ: {', '.join(differ)}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
