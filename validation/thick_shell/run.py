"""Thick film: the MD's shell inside d_c (form at d_c - w) or outside (form at d_c, rupture at d_c + w).

    python validation/thick_shell/run.py [--n 2000] [--seeds 3] [--t-end 1.0] [--runs DIR] [--workers 2]

From each seed's initial state the event-driven reference and three MD variants run to
t_end (in t0): the shell inside d_c with w = 0.01 (the default until this study),
outside with w = 0.01 (the default since) and outside with w = 0.02. Per variant: t0
fitted on t <= t0/2 (seed mean) against the event-driven t0, with the event-driven
seed-to-seed spread; the rms over samples of T_md / T_ed - 1 (seed by seed) against the
event-driven floor (each seed against the mean of the others); and the wall time. Writes
report.json and report.md beside this file; exits 1 unless the default's t0 is within
T0_TOLERANCE of the event-driven t0 and its rms T error within FLOOR_FACTOR floors.
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
VARIANTS = {
    "ed": ("ed", {}),
    "inside, w = 0.01": ("md", {"thick_shell": "inside"}),
    "outside, w = 0.01 (default)": ("md", {"thick_shell": "outside"}),
    "outside, w = 0.02": ("md", {"thick_shell": "outside", "shell_width": 0.02}),
}
T0_TOLERANCE = 0.01
"""Allowed |t0_md / t0_ed - 1| of the default: the thin film's MD is within +0.6 % (soft cores)."""
FLOOR_FACTOR = 2.0
"""Allowed rms T error of the default, in units of the event-driven seed-to-seed floor."""


def scene_of(n: int, seed: int, t_end: float, md: dict):
    from wetmd.scene import Scene

    return Scene.from_dict({"system": {"n_particles": n, "seed": seed}, "capillary": {"film": "thick"},
                            "run": {"t_end": t_end, "sample_interval": 0.0125, "snapshots": 2}, "md": md})


def one(job):
    """Run one (variant, seed) unless its file is complete; return its curve and wall time."""
    from wetmd.initial import initial_state
    from wetmd.io.h5md import RunFile
    from wetmd.runner import is_complete, run_to_file

    name, seed, n, t_end, folder = job
    engine, md = VARIANTS[name]
    scene = scene_of(n, seed, t_end, md)
    path = Path(folder) / f"{md.get('thick_shell', 'ed')}-{md.get('shell_width', 0.01)}-seed{seed}-{engine}.h5md"
    if not is_complete(path, scene):
        run_to_file(scene, engine, path, initial_state(scene), overwrite=True)
    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        return name, seed, t.tolist(), temperature.tolist(), float(run.metadata["wall_time"]), scene.t0


def main(argv=None):
    from wetmd import __version__
    from wetmd.provenance import source_commit
    from wetmd.analysis.cooling import fit_t0

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--runs", default="/tmp/wetmd-validation/thick-shell")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    Path(args.runs).mkdir(parents=True, exist_ok=True)
    jobs = [(name, seed, args.n, args.t_end, args.runs) for seed in range(1, args.seeds + 1) for name in VARIANTS]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(one, jobs))
    curves = {(name, seed): (np.array(t), np.array(temp), wall, t0) for name, seed, t, temp, wall, t0 in results}
    seeds = range(1, args.seeds + 1)
    t0_theory = curves[("ed", 1)][3]
    t_init = 45.0

    def t0_fits(name):
        return np.array([fit_t0(curves[(name, s)][0], curves[(name, s)][1], t_init, 0.5 * t0_theory) for s in seeds])

    ed_fits = t0_fits("ed")
    ed_t0, ed_sem = float(ed_fits.mean()), float(ed_fits.std(ddof=1) / math.sqrt(len(ed_fits)))
    times = curves[("ed", 1)][0]
    ed_curves = np.array([np.interp(times, *curves[("ed", s)][:2]) for s in seeds])
    floor = float(np.mean([np.sqrt(np.mean((ed_curves[k] / np.delete(ed_curves, k, 0).mean(0) - 1) ** 2))
                           for k in range(len(ed_curves))]))
    rows = []
    for name in VARIANTS:
        if name == "ed":
            continue
        fits = t0_fits(name)
        rms = [float(np.sqrt(np.mean((np.interp(times, *curves[(name, s)][:2]) / ed_curves[k] - 1) ** 2)))
               for k, s in enumerate(seeds)]
        rows.append({"variant": name, "t0": float(fits.mean()), "t0_error": float(fits.mean() / ed_t0 - 1),
                     "t0_error_in_sem": float((fits.mean() - ed_t0) / ed_sem), "rms_T_error": float(np.mean(rms)),
                     "wall_s": float(np.mean([curves[(name, s)][2] for s in seeds]))})
    commit = source_commit(HERE)
    report = {"command": "python validation/thick_shell/run.py " + " ".join(argv or []), "commit": commit,
              "version": __version__, "scene": scene_of(args.n, 1, args.t_end, {}).to_dict(), "seeds": args.seeds,
              "t0_theory": t0_theory, "t0_ed": ed_t0, "t0_ed_sem": ed_sem, "rms_T_floor": floor,
              "ed_wall_s": float(np.mean([curves[("ed", s)][2] for s in seeds])), "variants": rows}
    (HERE / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    lines = ["# Thick film: the MD's shell inside or outside d_c", "",
             f"N = {args.n}, phi = 1.95 %, thick film, d_c = 1.07, {args.seeds} seeds, to {args.t_end} t0; "
             f"commit {commit}, wetmd {__version__}.", "",
             f"Event-driven t0 = {ed_t0:.2f} +- {ed_sem:.2f} (theory {t0_theory:.2f}); rms T floor {floor:.4f}; "
             f"event-driven wall time {report['ed_wall_s']:.0f} s per run.", "",
             "| MD variant | t0 | t0 error | in standard errors | rms T error | wall s per run |",
             "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['variant']} | {r['t0']:.2f} | {r['t0_error']:+.2%} | {r['t0_error_in_sem']:+.1f} | "
              f"{r['rms_T_error']:.4f} | {r['wall_s']:.0f} |" for r in rows]
    (HERE / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    default = next(r for r in rows if "(default)" in r["variant"])
    ok = abs(default["t0_error"]) <= T0_TOLERANCE and default["rms_T_error"] <= FLOOR_FACTOR * floor
    print(f"default: t0 error {default['t0_error']:+.2%} (tolerance {T0_TOLERANCE:.0%}), rms T error "
          f"{default['rms_T_error']:.4f} (tolerance {FLOOR_FACTOR} x floor = {FLOOR_FACTOR * floor:.4f}): "
          f"{'pass' if ok else 'FAIL'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
