"""What one neighbour-list rebuild costs, part by part, beside the force kernel and the step.

    python validation/md_throughput/rebuild_cost.py [--n 8192] [--regime dilute] [--variants wet,bare]

Per variant (`wetmd bench`'s names) on the regime's start (`wetmd.bench.regime_start`: the
dilute gas at t = 0, or the clustered reference gas) after 600 steps: the step in captured
graph blocks [us per step] with the rebuilds it made per step, then each part of a rebuild
timed eagerly (median of 7): the whole rebuild with the reorder of the particles by cell
and without, the bridge table's collect, the cell grid (`NeighborList._bin`), the list kernel
(`build_neighbors`), the reorder alone, and one force kernel for scale. A rebuild's share
of the step is its cost times the rebuilds per step. The device side is private to the
engine (`MDEngine._layer`): this script measures it from outside, as a white-box test does.
"""

from __future__ import annotations

import argparse
import time


def timed(action, wp, repeats: int = 7) -> float:
    """Median wall time of `action` [us], the device synchronised after each call."""
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        wp.synchronize()
        out.append((time.perf_counter() - start) * 1e6)
    return sorted(out)[repeats // 2]


def measure(n: int, regime: str, variant: str) -> dict:
    import warp as wp

    from wetmd.bench import regime_start
    from wetmd.md import MDEngine

    scene, state = regime_start(n, variant, regime)
    engine = MDEngine(scene, state)
    engine.advance_to(engine.time + 600 * engine.dt)
    layer = engine._layer
    lists, stepper = layer.neighbors, layer.stepper
    blocks, rebuilds = 20, engine.rebuilds
    start = time.perf_counter()
    for _ in range(blocks):
        stepper.step_block()
    engine.wait()
    steps = blocks * 32
    row = {"step_us": (time.perf_counter() - start) / steps * 1e6, "rebuilds_per_step": (engine.rebuilds - rebuilds) / steps}
    parts = {
        "rebuild with reorder": lambda: stepper.rebuild(forced=True),
        "rebuild": lambda: stepper.rebuild(forced=False),
        "bridge collect": lambda: lists.bridges.collect(lists.rows, lists.flags),
        "cell grid": lists._bin,
        "build_neighbors": lambda: (lists.rows.active_count.zero_(), lists._build.launch()),
        "reorder": lists._reorder,
        "forces": stepper._force_launch.launch,
    }
    row.update({name: timed(action, wp) for name, action in parts.items()})
    row["rebuild share of the step"] = row["rebuild"] * row["rebuilds_per_step"] / row["step_us"]
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=8192)
    parser.add_argument("--regime", default="dilute", choices=("dilute", "clustered"))
    parser.add_argument("--variants", default="wet,bare")
    args = parser.parse_args(argv)
    for variant in args.variants.split(","):
        row = measure(args.n, args.regime, variant)
        print(f"{variant} ({args.regime}, N = {args.n}): " + ", ".join(
            f"{name} {value:.3g}" + ("" if name in ("rebuilds_per_step", "rebuild share of the step") else " us")
            for name, value in row.items()), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
