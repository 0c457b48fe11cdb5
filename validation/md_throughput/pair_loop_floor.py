"""The floor of the clustered gas's pair loop: what the force kernels cost against a loop
that only visits the neighbour list.

    python validation/md_throughput/pair_loop_floor.py [--n 8192] [--repeats 5] [--launches 200]

On the clustered reference gas (`wetmd.clustered`, tiled to N) after a short MD warm-up,
four loops over the same neighbour list and positions, timed in turn (`--repeats`
rounds, median), in nanoseconds per particle and per list pair:

* ``C``: the list walk in plain C (gcc -O2 -march=native): load the neighbour slot,
  the partner's position, add the periodic image the slot carries (if any), r^2, a
  square root for pairs in contact. Needs gcc.
* ``warp walk``: the same walk as a Warp kernel.
* ``bare forces``: wetmd's force kernel without bridges (the core-only variant).
* ``wet forces``: wetmd's force kernel of the thin film (bridge state per slot, the
  shell law), the one a run past t0 spends most of its step in.

Also the list's make-up per particle: pairs, bridged pairs, bridged pairs in the shell
law's flat part (skipped on r^2), in the shell, in core contact. Prints a table.
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

C_WALK = r"""
#include <math.h>
#define INDEX_BITS %(bits)d
#define INDEX_MASK %(mask)d
double walk(const double* x, const int* nb, const int* cnt, const int* active, int n_active, int stride,
            double L) {
  double acc = 0.0;
  for (int k = 0; k < n_active; k++) {
    int i = active[k];
    double x0 = x[3 * i], x1 = x[3 * i + 1], x2 = x[3 * i + 2];
    for (int s = 0; s < cnt[i]; s++) {
      int slot = nb[i * stride + s], j = slot & INDEX_MASK;
      double d[3] = {x[3 * j] - x0, x[3 * j + 1] - x1, x[3 * j + 2] - x2};
      if (slot != j) {
        int code = (slot >> INDEX_BITS) & 63;
        for (int a = 0; a < 3; a++) { int c = (code >> (2 * a)) & 3; if (c == 1) d[a] += L; else if (c == 2) d[a] -= L; }
      }
      double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (r2 < 1.0) acc += sqrt(r2);
    }
  }
  return acc;
}
"""


def engines(n: int):
    from wetmd.bench import regime_start
    from wetmd.md import MDEngine

    out = {}
    for variant in ("wet", "bare"):
        scene, state = regime_start(n, variant, "clustered")
        engine = MDEngine(scene, state)
        engine.advance_to(engine.time + 200 * engine.dt)
        out[variant] = engine
    return out


def warp_walk(wp):
    from wetmd.kernels.geometry import geometry_funcs

    slot_displacement = geometry_funcs(wp.float64, wp.vec3d, True)[2]

    @wp.kernel(enable_backward=False, module="pair_loop_floor")
    def walk(x: wp.array(dtype=wp.vec3d), neighbors: wp.array2d(dtype=wp.int32),
             neighbor_count: wp.array(dtype=wp.int32), active: wp.array(dtype=wp.int32), n_active: int,
             length: wp.float64, out: wp.array(dtype=wp.float64)):
        acc = wp.float64(0.0)
        for k in range(n_active):
            i = active[k]
            xi = x[i]
            for s in range(neighbor_count[i]):
                d = slot_displacement(neighbors[i, s], x, xi, length)
                r2 = wp.dot(d, d)
                if r2 < wp.float64(1.0):
                    acc += wp.sqrt(r2)
        out[0] = acc

    return walk


def c_walk(folder: Path):
    if shutil.which("gcc") is None:
        return None
    source, library = folder / "walk.c", folder / "walk.so"
    from wetmd.kernels.geometry import INDEX_BITS, INDEX_MASK

    source.write_text(C_WALK % {"bits": INDEX_BITS, "mask": INDEX_MASK})
    subprocess.run(["gcc", "-O2", "-march=native", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    lib = ctypes.CDLL(str(library))
    lib.walk.restype = ctypes.c_double
    lib.walk.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int, ctypes.c_int, ctypes.c_double]
    return lib.walk


def make_up(engine) -> dict:
    """Per particle: list pairs, bridged, bridged in the flat part, in the shell, in contact."""
    nl, model = engine._layer.neighbors, engine.model
    neighbors, count = nl.lists()
    bridged = engine._layer.table.slots.bridged_slots.numpy()  # each row's first slots: its bridged pairs
    x = engine._layer.arrays.particles.x.numpy()
    rows = np.repeat(np.arange(engine.n), count)
    slots = np.concatenate([np.arange(c) for c in count])
    r = np.linalg.norm(engine.box.minimum_image(x[neighbors[rows, slots]] - x[rows]), axis=1)
    bond = slots < bridged[rows] if bridged.shape[0] == engine.n else np.zeros(len(r), bool)
    shell = model.rupture_distance - model.shell_width
    return {"pairs": len(r) / engine.n, "bridged": bond.sum() / engine.n,
            "bridged flat": (bond & (r > 1.0) & (r < shell)).sum() / engine.n,
            "bridged in shell": (bond & (r >= shell)).sum() / engine.n, "in contact": (r < 1.0).sum() / engine.n}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=8192)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--launches", type=int, default=200)
    args = parser.parse_args(argv)
    from wetmd.md.warp_runtime import init_warp

    wp = init_warp()
    by_variant = engines(args.n)
    wet = by_variant["wet"]
    nl = wet._layer.neighbors
    n_active = nl.n_active
    pairs = int(nl.rows.neighbor_count.numpy().sum())
    out = wp.zeros(1, dtype=wp.float64, device=wet._layer.device)
    walk = warp_walk(wp)
    listed = (wet._layer.arrays.particles.x, nl.rows.neighbors, nl.rows.neighbor_count, nl.rows.active)
    walk_args = [*listed, n_active, wp.float64(wet.model.length), out]
    loops = {"warp walk": lambda: wp.launch(walk, 1, inputs=walk_args, device=wet._layer.device),
             "bare forces": by_variant["bare"]._layer.stepper.read_out_forces, "wet forces": wet._layer.stepper.read_out_forces}
    with tempfile.TemporaryDirectory() as folder:
        c = c_walk(Path(folder))
        if c is not None:
            arrays = [np.ascontiguousarray(a.numpy()) for a in listed]
            pointers = [a.ctypes.data for a in arrays]
            stride = arrays[1].shape[1]
            loops = {"C": lambda: c(*pointers, n_active, stride, wet.model.length), **loops}
        times = {name: [] for name in loops}
        for name, loop in loops.items():
            loop()  # compiled, caches warm
        wp.synchronize()
        for _ in range(args.repeats):
            for name, loop in loops.items():
                start = time.perf_counter()
                for _ in range(args.launches):
                    loop()
                wp.synchronize()
                times[name].append((time.perf_counter() - start) / args.launches)
    pairs_bare = int(by_variant["bare"]._layer.neighbors.rows.neighbor_count.numpy().sum())
    lines = [f"Clustered gas, N = {wet.n}, one CPU core, median of {args.repeats} rounds of {args.launches} launches",
             "", "| loop | ns per particle | ns per list pair | / C walk |", "| --- | --- | --- | --- |"]
    floor = statistics.median(times["C"]) if "C" in times else None
    for name, samples in times.items():
        seconds = statistics.median(samples)
        per_pair = seconds / (pairs_bare if name == "bare forces" else pairs) * 1e9
        ratio = f"{seconds / floor:.2f}" if floor else "-"
        lines.append(f"| {name} | {seconds / wet.n * 1e9:.1f} | {per_pair:.2f} | {ratio} |")
    lines += ["", "List make-up per particle (wet list; bare: "
              f"{make_up(by_variant['bare'])['pairs']:.2f} pairs): "
              + ", ".join(f"{k} {v:.3f}" for k, v in make_up(wet).items())]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
