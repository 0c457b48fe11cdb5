"""The MD's shell placement and stiffness rule before t0, both films, against the event-driven model.

    python validation/md_defaults/run.py [--films thin,thick] [--n 2000] [--seeds 3] [--t-end 1.0]
        [--workers 2]

From each seed's initial state the event-driven reference and the film's MD variants
(`VARIANTS`: the shell inside or outside d_c, the core stiffness fixed or adaptive) run
to t_end (in t0). Per variant: t0 fitted on t <= t0/2 (seed mean) against the
event-driven t0, with the event-driven seed-to-seed spread; the rms over samples of
T_md / T_ed - 1 (seed by seed) against the event-driven floor (each seed against the
mean of the others); and the wall time. The runs lie in the run cache
(`wetmd.study.runs_folder`, study "md_defaults"), reused when complete. Every variant names all the keys it studies, so
its runs do not depend on the defaults of the day; the one marked "(default)" must
resolve to today's default model (checked). Writes report-<film>.json and report-<film>.md beside this
file; exits 1 unless each film's default has its t0 within T0_TOLERANCE of the
event-driven t0 and its rms T error within FLOOR_FACTOR floors.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from wetmd import study

HERE = Path(__file__).parent
SHELL = {"force_law": "shell"}
"""The law this study is about, named: the default law is the square well since 2026-12-17."""
FIXED, ADAPTIVE = {**SHELL, "adaptive_stiffness": False}, {**SHELL, "adaptive_stiffness": True}
VARIANTS = {
    "thick": {
        "ed": ("ed", {}),
        "inside, w = 0.01": ("md", {"thick_shell": "inside", "shell_width": 0.01, **FIXED}),
        "outside, w = 0.01": ("md", {"thick_shell": "outside", "shell_width": 0.01, **FIXED}),
        "outside, w = 0.02": ("md", {"thick_shell": "outside", "shell_width": 0.02, **FIXED}),
        "outside, w = 0.01, adaptive (default)": ("md", {"thick_shell": "outside", "shell_width": 0.01, **ADAPTIVE}),
    },
    "thin": {
        "ed": ("ed", {}),
        "inside, k fixed": ("md", {"thin_shell": "inside", **FIXED}),
        "outside, k fixed": ("md", {"thin_shell": "outside", **FIXED}),
        "outside, adaptive (default)": ("md", {"thin_shell": "outside", **ADAPTIVE}),
    },
}
"""Per film: variant name -> (engine, md keys)."""
T0_TOLERANCE = 0.01
"""Allowed |t0_md / t0_ed - 1| of the default: the thin film's MD with its earlier defaults was within +0.6 %
(soft cores)."""
FLOOR_FACTOR = 2.0
"""Allowed rms T error of the default, in units of the event-driven seed-to-seed floor."""


def scene_of(film: str, n: int, seed: int, t_end: float, md: dict):
    return study.scene(system={"n_particles": n, "seed": seed}, capillary={"film": film},
                       run={"t_end": t_end, "sample_interval": 0.0125, "snapshots": 2}, md=md)


def run_name(film: str, engine: str, md: dict, seed: int) -> str:
    """File name of one run: the film, the engine and the md keys it sets."""
    keys = "-".join(f"{k}={v}" for k, v in sorted(md.items()))
    return f"{film}-{engine}{'-' + keys if keys else ''}-seed{seed}.h5md"


def one(job):
    """Run one (film, variant, seed) unless its file is complete; return its curve and wall time."""
    from wetmd.io.h5md import RunFile

    film, name, seed, n, t_end, folder = job
    engine, md = VARIANTS[film][name]
    scene = scene_of(film, n, seed, t_end, md)
    path = Path(folder) / run_name(film, engine, md, seed)
    _, wall = study.ensure(scene, engine, path, label="md_defaults")
    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        return film, name, seed, t.tolist(), temperature.tolist(), wall, scene.t0


def check_default_label(film: str) -> None:
    """The variant marked "(default)" must resolve to today's default MD model."""
    from wetmd.md.model import MDModel

    for name, (engine, keys) in VARIANTS[film].items():
        if "(default)" in name and MDModel.of(scene_of(film, 2000, 1, 1.0, keys)) != MDModel.of(
                scene_of(film, 2000, 1, 1.0, {})):
            raise SystemExit(f"md_defaults: the {film} variant {name!r} ({keys}) is not today's default")


def film_report(film: str, curves: dict, args) -> tuple[dict, bool]:
    """The report of one film and whether its default passes."""
    from wetmd.analysis.cooling import fit_t0

    seeds = range(1, args.seeds + 1)
    t0_theory = curves[(film, "ed", 1)][3]
    t_init = 45.0

    def t0_fits(name):
        return np.array([fit_t0(curves[(film, name, s)][0], curves[(film, name, s)][1], t_init, 0.5 * t0_theory)
                         for s in seeds])

    ed_fits = t0_fits("ed")
    ed_t0, ed_sem = float(ed_fits.mean()), study.standard_error(ed_fits)
    times = curves[(film, "ed", 1)][0]
    ed_curves = np.array([np.interp(times, *curves[(film, "ed", s)][:2]) for s in seeds])
    floor = float(np.mean([np.sqrt(np.mean((ed_curves[k] / np.delete(ed_curves, k, 0).mean(0) - 1) ** 2))
                           for k in range(len(ed_curves))]))
    rows = []
    for name in VARIANTS[film]:
        if name == "ed":
            continue
        fits = t0_fits(name)
        rms = [float(np.sqrt(np.mean((np.interp(times, *curves[(film, name, s)][:2]) / ed_curves[k] - 1) ** 2)))
               for k, s in enumerate(seeds)]
        rows.append({"variant": name, "md": VARIANTS[film][name][1], "t0": float(fits.mean()),
                     "t0_error": float(fits.mean() / ed_t0 - 1), "t0_error_in_sem": float((fits.mean() - ed_t0) / ed_sem),
                     "rms_T_error": float(np.mean(rms)),
                     "wall_s": float(np.mean([curves[(film, name, s)][2] for s in seeds]))})
    default = next(r for r in rows if "(default)" in r["variant"])
    passed = abs(default["t0_error"]) <= T0_TOLERANCE and default["rms_T_error"] <= FLOOR_FACTOR * floor
    return {"film": film, "seeds": args.seeds, "t0_theory": t0_theory, "t0_ed": ed_t0, "t0_ed_sem": ed_sem,
            "rms_T_floor": floor, "ed_wall_s": float(np.mean([curves[(film, "ed", s)][2] for s in seeds])),
            "variants": rows, "passed": passed}, passed


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--films", default="thin,thick")
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    films = study.listed(parser, "--films", args.films, sorted(VARIANTS))
    if args.seeds < 2:
        parser.error(f"--seeds {args.seeds}: at least 2 (the floor compares seeds)")
    runs = str(study.runs_folder("md_defaults"))
    jobs = [(film, name, seed, args.n, args.t_end, runs) for film in films
            for seed in range(1, args.seeds + 1) for name in VARIANTS[film]]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(one, jobs))
    curves = {(film, name, seed): (np.array(t), np.array(temp), wall, t0)
              for film, name, seed, t, temp, wall, t0 in results}
    made = study.provenance(__file__, argv)
    failed = []
    for film in films:
        check_default_label(film)
        report, passed = film_report(film, curves, args)
        report.update(made, scene=scene_of(film, args.n, 1, args.t_end, {}).to_dict())
        default = next(r for r in report["variants"] if "(default)" in r["variant"])
        lines = [f"# The MD before t0, {film} film: shell inside or outside d_c, stiffness fixed or adaptive", "",
                 f"`{made['command']}`; N = {args.n}, phi = 1.95 %, walls in z, {film} film, d_c = 1.07, "
                 f"{args.seeds} seeds, to {args.t_end} t0; commit {made['commit']}, wetmd {made['version']}.", "",
                 f"Event-driven t0 = {report['t0_ed']:.2f} +- {report['t0_ed_sem']:.2f} (theory "
                 f"{report['t0_theory']:.2f}); rms T floor {report['rms_T_floor']:.4f}; event-driven wall time "
                 f"{report['ed_wall_s']:.0f} s per run.", "",
                 "| MD variant | t0 | t0 error | in standard errors | rms T error | wall s per run |",
                 "| --- | --- | --- | --- | --- | --- |"]
        lines += [f"| {r['variant']} | {r['t0']:.2f} | {r['t0_error']:+.2%} | {r['t0_error_in_sem']:+.1f} | "
                  f"{r['rms_T_error']:.4f} | {r['wall_s']:.0f} |" for r in report["variants"]]
        lines += ["", f"Default: t0 error {default['t0_error']:+.2%} (tolerance {T0_TOLERANCE:.0%}), rms T error "
                      f"{default['rms_T_error']:.4f} (tolerance {FLOOR_FACTOR} x floor = "
                      f"{FLOOR_FACTOR * report['rms_T_floor']:.4f}): {'pass' if passed else 'FAIL'}."]
        study.write_report(HERE, f"report-{film}", report, lines)
        failed += [] if passed else [f"{film} film's default"]
    line, status = study.verdict(failed)
    print(line)
    return status


if __name__ == "__main__":
    raise SystemExit(main(__import__("sys").argv[1:]))
