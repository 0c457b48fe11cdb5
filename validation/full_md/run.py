"""The full-MD cross-check: every bridge law of the MD against the event-driven square well.

    python validation/full_md/run.py [--n 4096] [--seeds 3] [--films thin,thick]
        [--dc 1.01,1.035,1.07] [--laws shell,well,constant,willett,rabinovich] [--t-end 1.0] [--workers 2]

The paper's gas in the paper's box (walls in z, phi = 1.95 %, T0 = 45 dE) at each film and
rupture distance d_c: for each seed the event-driven engine (the square well, the paper's
model) and the MD with each force law (`md.force_law`; every other MD key at its
default) run from the same initial state to `--t-end` t0. The square-well laws (`shell`,
`well`) are the paper's model in the MD; the realistic laws (`constant`, `willett`,
`rabinovich`: a force over the whole bridge) are what a real bridge does, and their
difference from the event-driven engine is the result: how good the square well is at
that d_c. Every run lies in the run cache (`wetmd.study.runs_folder`, study "full_md"),
reused when complete, resumed when killed; one event-driven run serves every law.

Per (law, film, d_c): t0 fitted on t <= t0/2 (seed by seed, `wetmd.analysis.cooling.fit_t0`)
as the paired ratio MD / event-driven; ruptures per particle at t_end (paired difference);
the rms over samples of T_md / T_ed - 1; each with its paired standard error beside the
event-driven seed noise. A square-well law agrees when its t0 ratio is within
T0_TOLERANCE and its ruptures within RUPTURE_TOLERANCE (relative) of the event-driven
engine's, each plus two paired standard errors; the realistic laws are reported
(``agrees`` null). Writes report.json (a list of rows), report.md and full_md.png beside
this file; exits 1 when the default law (`well`) disagrees anywhere. With ``--cached`` it
runs nothing and reports every (law, film, d_c) asked for whose runs, all seeds and the
event-driven ones, are complete in the run cache (a set made piece by piece).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from wetmd.kernels.bridge_laws import LAWS

from wetmd import study

HERE = Path(__file__).parent
STUDY = "full_md"
SQUARE_WELL_LAWS = ("shell", "well")
"""The laws that model the paper's square well, held to the event-driven engine."""
CHECKED = LAWS[0]
"""The law whose disagreement sets the exit status: the default (the registry's first)."""
T0_TOLERANCE = 0.02
"""Allowed |t0_md / t0_ed - 1| of a square-well law, beside two paired standard errors
(validation/md_defaults holds the default to 1 % at N = 2000)."""
RUPTURE_TOLERANCE = 0.01
"""Allowed |ruptures_md / ruptures_ed - 1| at t_end of a square-well law, beside two paired
standard errors."""
SAMPLE_INTERVAL = 0.01
"""[t0] between samples."""
OUT_OF_REACH = ("T_diff_3t0", "fractal_dimension_rg_diff", "coordination_diff")
"""The report's keys past t0 (N = 2000 to 3 t0), not measured here (null)."""


def scene_of(n: int, film: str, dc: float, seed: int, t_end: float, law: str | None = None):
    """One run's scene; `law` None: the event-driven engine's (no md keys)."""
    return study.scene(system={"n_particles": n, "seed": seed, "boundaries": "walls-z"},
                       capillary={"film": film, "rupture_distance": dc},
                       run={"t_end": t_end, "sample_interval": SAMPLE_INTERVAL, "snapshots": 2},
                       md={"force_law": law} if law else {})


def run_path(n: int, film: str, dc: float, seed: int, law: str | None) -> Path:
    """One run's file in the run cache; `law` None: the event-driven engine's."""
    tag = f"md-{law}" if law else "ed"
    return study.runs_folder(STUDY) / f"{tag}-n{n}-{film}-dc{dc}-seed{seed}.h5md"


def one(job) -> tuple:
    """Make or reuse one run; its T(t), rupture count at the end, t0 fit and wall time."""
    from wetmd.analysis.cooling import fit_t0
    from wetmd.io.h5md import RunFile

    n, film, dc, seed, t_end, law = job
    scene = scene_of(n, film, dc, seed, t_end, law)
    engine = "md" if law else "ed"
    path = run_path(n, film, dc, seed, law)
    _, wall = study.ensure(scene, engine, path, label=f"full_md {law or 'ed'}")
    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        _, ruptures = run.observable("rupture_count")
    t0 = fit_t0(t, temperature, scene["system"]["temperature"], 0.5 * scene.t0)
    return job, {"time": t, "temperature": temperature, "ruptures_per_particle": float(ruptures[-1]) / n,
                 "t0": t0, "wall_s": wall}


def row(law: str, film: str, dc: float, n: int, runs: dict, seeds: list[int], commit: str) -> dict:
    """The report row of one law at one (film, d_c): paired against the event-driven runs."""
    ed = [runs[(film, dc, s, None)] for s in seeds]
    md = [runs[(film, dc, s, law)] for s in seeds]
    t0 = study.paired_difference([m["t0"] for m in md], [e["t0"] for e in ed])
    ruptures = study.paired_difference([m["ruptures_per_particle"] for m in md],
                                       [e["ruptures_per_particle"] for e in ed], relative=False)
    ruptures_relative = study.paired_difference([m["ruptures_per_particle"] for m in md],
                                                [e["ruptures_per_particle"] for e in ed])
    rms = [float(np.sqrt(np.mean((np.interp(e["time"], m["time"], m["temperature"]) / e["temperature"] - 1) ** 2)))
           for m, e in zip(md, ed)]
    agrees = None
    if law in SQUARE_WELL_LAWS:
        agrees = bool(abs(t0["difference"]) <= T0_TOLERANCE + 2 * np.nan_to_num(t0["paired_se"])
                      and abs(ruptures_relative["difference"])
                      <= RUPTURE_TOLERANCE + 2 * np.nan_to_num(ruptures_relative["paired_se"]))
    return {"force_law": law, "film": film, "rupture_distance": dc, "n_particles": n, "boundaries": "walls-z",
            "seeds": len(seeds), "t0_md_over_ed": 1.0 + t0["difference"], "t0_md_over_ed_se": t0["paired_se"],
            "t0_ed_noise": t0["reference_noise"], "ruptures_per_particle_diff": ruptures["difference"],
            "ruptures_per_particle_diff_se": ruptures["paired_se"],
            "ruptures_per_particle_ed": ruptures["reference"], "ruptures_ed_noise": ruptures["reference_noise"],
            "rms_T_deviation": float(np.mean(rms)), "md_wall_s": float(np.mean([m["wall_s"] for m in md])),
            "ed_wall_s": float(np.mean([e["wall_s"] for e in ed])),
            **{key: None for key in OUT_OF_REACH}, "agrees": agrees, "commit": commit}


def figure(rows: list[dict]):
    """t0 ratio and rupture difference against d_c, one line per (law, film)."""
    plt = study.pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    keys = sorted({(r["force_law"], r["film"]) for r in rows}, key=lambda k: (LAWS.index(k[0]), k[1]))
    for k, (law, film) in enumerate(keys):
        mine = sorted((r for r in rows if (r["force_law"], r["film"]) == (law, film)), key=lambda r: r["rupture_distance"])
        dc = [r["rupture_distance"] for r in mine]
        style = dict(color=f"C{LAWS.index(law)}", ls="-" if film == "thin" else "--", marker="o", ms=3,
                     label=f"{law}, {film}")
        left.errorbar(dc, [r["t0_md_over_ed"] for r in mine], yerr=[2 * np.nan_to_num(r["t0_md_over_ed_se"])
                                                                   for r in mine], capsize=2, **style)
        right.errorbar(dc, [r["ruptures_per_particle_diff"] for r in mine],
                       yerr=[2 * np.nan_to_num(r["ruptures_per_particle_diff_se"]) for r in mine], capsize=2, **style)
    left.axhspan(1 - T0_TOLERANCE, 1 + T0_TOLERANCE, color="0.9", label=f"square well's tolerance {T0_TOLERANCE:.0%}")
    left.set(xlabel="d_c [d]", ylabel="t0 MD / event-driven (2 paired s.e.)", title="t0 against the square well")
    right.axhline(0.0, color="0.5", lw=0.8)
    right.set(xlabel="d_c [d]", ylabel="ruptures per particle at t_end, MD - event-driven",
              title="ruptures against the square well")
    left.legend(fontsize=6)
    fig.tight_layout()
    return fig


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4096)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--films", default="thin,thick")
    parser.add_argument("--dc", default="1.01,1.035,1.07")
    parser.add_argument("--laws", default=",".join(LAWS))
    parser.add_argument("--t-end", type=float, default=1.0, help="[t0]")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--cached", action="store_true",
                        help="run nothing: report the cases whose runs are all complete in the run cache")
    args = parser.parse_args(argv)
    laws, films = study.listed(parser, "--laws", args.laws, LAWS), study.listed(parser, "--films", args.films,
                                                                               ("thin", "thick"))
    if args.seeds < 2:
        parser.error(f"--seeds {args.seeds}: at least 2 (the paired standard errors)")
    values, seeds = [float(v) for v in args.dc.split(",")], list(range(1, args.seeds + 1))
    # the event-driven runs first: the longest jobs, shared by every law
    jobs = [(args.n, film, dc, seed, args.t_end, law) for law in [None, *laws] for film in films for dc in values
            for seed in seeds]
    if args.cached:
        from wetmd.runner import is_complete

        jobs = [job for job in jobs if is_complete(run_path(*job[:4], job[5]), scene_of(*job))]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = {(job[1], job[2], job[3], job[5]): result for job, result in pool.map(one, jobs)}
    made = study.provenance(__file__, argv)
    rows = [row(law, film, dc, args.n, runs, seeds, made["commit"]) for law in laws for film in films
            for dc in values if all((film, dc, s, k) in runs for s in seeds for k in (None, law))]
    lines = ["# The full-MD cross-check: every bridge law against the event-driven square well", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}. N = {args.n}, phi = 1.95 %, "
             f"walls in z, {args.seeds} seeds, to {args.t_end:g} t0; every MD key but the law at its default. "
             "Paired over seeds (the same initial states): mean +- standard error [event-driven seed noise].", "",
             "| law | film | d_c | t0 MD / ED | ruptures per particle, MD - ED (ED's) | rms T deviation | "
             "MD / ED wall s | agrees |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        agrees = "reported" if r["agrees"] is None else "yes" if r["agrees"] else "NO"
        lines.append(f"| {r['force_law']} | {r['film']} | {r['rupture_distance']} | {r['t0_md_over_ed']:.4f} +- "
                     f"{r['t0_md_over_ed_se']:.4f} [{r['t0_ed_noise']:.4f}] | {r['ruptures_per_particle_diff']:+.3f} "
                     f"+- {r['ruptures_per_particle_diff_se']:.3f} ({r['ruptures_per_particle_ed']:.2f} "
                     f"[{r['ruptures_ed_noise']:.3f}]) | {r['rms_T_deviation']:.4f} | {r['md_wall_s']:.0f} / "
                     f"{r['ed_wall_s']:.0f} | {agrees} |")
    failed = [f"{r['force_law']} {r['film']} d_c = {r['rupture_distance']}" for r in rows
              if r["force_law"] == CHECKED and r["agrees"] is False]
    line, status = study.verdict(failed, f" by the {CHECKED} law")
    lines += ["", f"Square-well laws: t0 within {T0_TOLERANCE:.0%} and ruptures within {RUPTURE_TOLERANCE:.0%} of the "
                  f"event-driven engine's, each beside two paired standard errors. Not measured here (null in "
                  f"report.json): {', '.join(OUT_OF_REACH)} (N = 2000 to 3 t0). {line}"]
    study.write_report(HERE, "report", [{**r, "scene": scene_of(args.n, r["film"], r["rupture_distance"], 1,
                                                                 args.t_end, r["force_law"]).to_dict()}
                                        for r in rows], lines, {"full_md.png": figure(rows)})
    return status


if __name__ == "__main__":
    raise SystemExit(main())
