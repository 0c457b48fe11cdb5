"""The full-MD cross-check: every bridge law of the MD against the event-driven square well.

    python validation/full_md/run.py [--sets to-t0,past-t0] [--seeds 3] [--films thin,thick]
        [--dc 1.01,1.035,1.07] [--laws well,shell,constant,willett,rabinovich] [--workers 2] [--cached]

The paper's gas in the paper's box (walls in z, phi = 1.95 %, T0 = 45 dE) at each film and
rupture distance d_c: for each seed the event-driven engine (the square well, the paper's
model) and the MD with each force law (`md.force_law`; every other MD key at its
default) run from the same initial state. Two sets (SETS): to t0 at N = 4096, d_c =
1.01, 1.035, 1.07, both films; into the clustered gas, to 3 t0 at N = 2000, d_c = 1.07
(both films) and 1.035 (thin). The square-well laws (`shell`, `well`) are the paper's model
in the MD; the realistic laws (`constant`, `willett`, `rabinovich`: a force over the whole
bridge) are what a real bridge does, and their difference from the event-driven engine is
the result: how good the square well is at that d_c. Every run lies in the run cache
(`wetmd.study.runs_folder`, study "full_md"), reused when complete, resumed when killed;
one event-driven run serves every law.

Per (law, N, film, d_c): t0 fitted on t <= t0/2 (seed by seed, `wetmd.analysis.cooling.fit_t0`)
as the paired ratio MD / event-driven; ruptures per particle at t_end (paired difference);
the rms over samples of T_md / T_ed - 1; the MD's energy error per particle (its books'
change over the run, seed mean: the integrator's own share); past t0 also PAST_STATISTICS at t_end; each with
its paired standard error beside the event-driven seed noise. A square-well law's verdict
(`verdict_checks`) judges paired Student-t intervals on seeds - 1 degrees of freedom: t0,
T(t) over the run and, past t0, T, bridges, coordination and ruptures since t0 at t_end;
it differs where an interval lies wholly beyond its tolerance. The realistic laws are
reported (``agrees`` null). Writes
report.json (a list of rows), report.md and full_md.png beside this file; exits 1 when the
default law (`well`) disagrees anywhere. With ``--cached`` it runs nothing and reports every
case asked for whose runs, all seeds and the event-driven ones, are complete in the run
cache (a set made piece by piece).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from wetmd.kernels.bridge_laws import LAWS

from wetmd import paired, study

HERE = Path(__file__).parent
STUDY = "full_md"
SQUARE_WELL_LAWS = ("shell", "well")
"""The laws that model the paper's square well, held to the event-driven engine."""
CHECKED = LAWS[0]
"""The law whose disagreement sets the exit status: the default (the registry's first)."""
T0_TOLERANCE = 0.02
"""Allowed t0_md / t0_ed - 1 of a square-well law (validation/md_defaults holds the default
to 1 % at N = 2000)."""
T_SERIES_TOLERANCE = 0.03
"""Allowed deviation of T_md / T_ed over the run, the window's mean (`wetmd.paired.series_checks`;
`wetmd compare`'s default); its largest excursion is allowed twice this."""
PAST_TOLERANCE = 0.05
"""Allowed MD / ED - 1 at t_end past t0 of a square-well law, in T, bridges per particle,
coordination in the largest cluster and ruptures since t0 (validation/clustered's tolerance
at 3 t0)."""
PAST_CHECKS = {"temperature": "T", "bridges_per_particle": "bridges per particle",
               "largest_cluster_coordination": "coordination in the largest cluster"}
"""The statistics at t_end past t0 that a square-well law's verdict judges, with their names
in it; with the ruptures counted since t0. Not the ruptures since t = 0: the energy books
fix those to within the kinetic energy left."""
SETS = {  # name: (N, t_end [t0], the (film, d_c) cases)
    "to-t0": (4096, 1.0, [(film, dc) for film in ("thin", "thick") for dc in (1.01, 1.035, 1.07)]),
    "past-t0": (2000, 3.0, [("thin", 1.07), ("thick", 1.07), ("thin", 1.035)]),
}
"""The two sets of runs: the cooling to t0 at N = 4096 at three d_c, both films; the
clustered gas to 3 t0 at N = 2000 where the event-driven runs fit this machine."""
SAMPLE_INTERVAL = 0.01
"""[t0] between samples."""
SNAPSHOT_SPACING = 0.5
"""[t0] between the full states of a run past t0 (the cluster statistics)."""
PAST_STATISTICS = {  # statistic at t_end: (report key, relative difference)
    "temperature": ("T_diff_3t0", True),
    "bridges_per_particle": ("bridges_per_particle_diff", False),
    "cluster_count": ("cluster_count_diff", True),
    "mean_cluster_mass": ("mean_cluster_mass_diff", True),
    "fractal_dimension_rg": ("fractal_dimension_rg_diff", False),
    "largest_cluster_coordination": ("coordination_diff", False),
    "T_rot_over_T_tr": ("T_rot_over_T_tr_diff", False),
}
"""The statistics past t0 (a run to t_end > 1 t0), paired MD against event-driven at t_end:
relative (MD / ED - 1) or absolute (MD - ED). Null in the rows of runs to t0."""
ROW_NUMBERS = ("t0_md_over_ed", "t0_md_over_ed_se", "t0_ed_noise", "ruptures_per_particle_diff",
               "ruptures_per_particle_diff_se", "ruptures_per_particle_ed", "ruptures_ed_noise", "rms_T_deviation",
               "energy_error_per_particle", "md_wall_s", "ed_wall_s")
"""The numbers of a row besides PAST_STATISTICS' (null where a run stopped)."""
FRACTAL_FROM = 2.0
"""[t0] The fractal dimension of a run past t0 pools the clusters of its snapshots from
this time on (one snapshot of N = 2000 holds too few clusters of mass >= 10)."""


def scene_of(n: int, film: str, dc: float, seed: int, t_end: float, law: str | None = None):
    """One run's scene; `law` None: the event-driven engine's (no md keys). A run to t0 keeps
    its first and last states; one past t0 a snapshot every SNAPSHOT_SPACING t0."""
    snapshots = 2 if t_end <= 1.0 else round(t_end / SNAPSHOT_SPACING) + 1
    return study.scene(system={"n_particles": n, "seed": seed, "boundaries": "walls-z"},
                       capillary={"film": film, "rupture_distance": dc},
                       run={"t_end": t_end, "sample_interval": SAMPLE_INTERVAL, "snapshots": snapshots},
                       md={"force_law": law} if law else {})


def run_path(n: int, film: str, dc: float, seed: int, law: str | None, t_end: float = 1.0) -> Path:
    """One run's file in the run cache; `law` None: the event-driven engine's."""
    tag = f"md-{law}" if law else "ed"
    reach = "" if t_end == 1.0 else f"-to{t_end:g}t0"
    return study.runs_folder(STUDY) / f"{tag}-n{n}-{film}-dc{dc}-seed{seed}{reach}.h5md"


def one(job) -> tuple:
    """Make or reuse one run; its T(t), rupture count at the end, t0 fit and wall time."""
    from wetmd.analysis.cooling import fit_t0
    from wetmd.errors import SimulationError
    from wetmd.io.h5md import RunFile

    n, film, dc, seed, t_end, law = job
    scene = scene_of(n, film, dc, seed, t_end, law)
    engine = "md" if law else "ed"
    path = run_path(n, film, dc, seed, law, t_end)
    try:
        _, wall = study.ensure(scene, engine, path, label=f"full_md {law or 'ed'}")
    except SimulationError as err:  # a law that cannot run this gas at its defaults: a result
        return job, {"stopped": str(err)}
    with RunFile(path) as run:
        t, temperature = run.observable("temperature")
        _, ruptures = run.observable("rupture_count")
        past = past_statistics(run, scene) if t_end > 1.0 else None
        books = energy_error(run, n) if law else None  # the event-driven engine's books are exact
    t0 = fit_t0(t, temperature, scene["system"]["temperature"], 0.5 * scene.t0)
    since_t0 = float(ruptures[-1] - np.interp(scene.t0, t, ruptures)) / n
    return job, {"time": t, "temperature": temperature, "ruptures_per_particle": float(ruptures[-1]) / n,
                 "ruptures_since_t0": since_t0, "t0": t0, "wall_s": wall, "past": past, "energy_error": books}


def energy_error(run, n: int) -> float:
    """[dE per particle] E_kin + E_pot + E_diss at a run's end less at its start: what the MD's
    step gained (lost, negative) over the run, beside the differences the laws make (the
    event-driven engine's books are exact)."""
    books = [run.observable(name)[1] for name in ("kinetic_energy", "potential_energy", "dissipated_energy")]
    total = sum(books)
    return float(total[-1] - total[0]) / n


def past_statistics(run, scene) -> dict:
    """PAST_STATISTICS of a run past t0: each at its last snapshot (t_end), the fractal
    dimension over the clusters of its snapshots from FRACTAL_FROM t0 on."""
    from wetmd.analysis import fractal_dimension
    from wetmd.analysis.snapshot import snapshot_statistics

    late = [snapshot_statistics(run.snapshot(k), scene) for k, time in enumerate(run.snapshot_times())
            if time >= FRACTAL_FROM * scene.t0 * (1 - 1e-9)]
    stats = {key: late[-1][key] for key in PAST_STATISTICS if key in late[-1]}
    stats["fractal_dimension_rg"] = fractal_dimension(np.concatenate([s["masses"] for s in late]),
                                                      np.concatenate([s["radii"] for s in late]))
    return stats


def row(law: str, film: str, dc: float, n: int, t_end: float, runs: dict, seeds: list[int], commit: str) -> dict:
    """The report row of one law at one (N, film, d_c): paired against the event-driven runs;
    where a run of the law stopped (`wetmd.errors.SimulationError`), its message, every
    number null and a square-well law disagreeing."""
    ed = [runs[(n, film, dc, s, None)] for s in seeds]
    md = [runs[(n, film, dc, s, law)] for s in seeds]
    stops = [f"seed {s}: {m['stopped']}" for s, m in zip(seeds, md) if "stopped" in m]
    if stops:
        return {"force_law": law, "film": film, "rupture_distance": dc, "n_particles": n, "boundaries": "walls-z",
                "seeds": len(seeds), "t_end_t0": t_end, "stopped": "; ".join(stops),
                **{key: None for key in ROW_NUMBERS}, **{key: None for key in past_rows(None, None)},
                "checks": [], "verdict_reason": "stopped", "agrees": False if law in SQUARE_WELL_LAWS else None,
                "commit": commit}
    t0 = study.paired_difference([m["t0"] for m in md], [e["t0"] for e in ed])
    ruptures = study.paired_difference([m["ruptures_per_particle"] for m in md],
                                       [e["ruptures_per_particle"] for e in ed], relative=False)
    rms = [float(np.sqrt(np.mean((np.interp(e["time"], m["time"], m["temperature"]) / e["temperature"] - 1) ** 2)))
           for m, e in zip(md, ed)]
    past = past_rows(md, ed)
    agrees, checks, reason = None, [], "reported: a realistic bridge carries no tolerance"
    if law in SQUARE_WELL_LAWS:
        checks = verdict_checks(md, ed, scene_of(n, film, dc, seeds[0], t_end).t0, t_end)
        decided, reason = paired.verdict(checks)
        agrees = None if decided is None else decided == "agree"
    return {"force_law": law, "film": film, "rupture_distance": dc, "n_particles": n, "boundaries": "walls-z",
            "seeds": len(seeds), "t0_md_over_ed": 1.0 + t0["difference"], "t0_md_over_ed_se": t0["paired_se"],
            "t0_ed_noise": t0["reference_noise"], "ruptures_per_particle_diff": ruptures["difference"],
            "ruptures_per_particle_diff_se": ruptures["paired_se"],
            "ruptures_per_particle_ed": ruptures["reference"], "ruptures_ed_noise": ruptures["reference_noise"],
            "rms_T_deviation": float(np.mean(rms)),
            "energy_error_per_particle": float(np.mean([m["energy_error"] for m in md])),
            "md_wall_s": float(np.mean([m["wall_s"] for m in md])),
            "ed_wall_s": float(np.mean([e["wall_s"] for e in ed])), "t_end_t0": t_end, "stopped": None,
            **past, "checks": [c.to_dict() for c in checks], "verdict_reason": reason, "agrees": agrees,
            "commit": commit}


def verdict_checks(md: list[dict], ed: list[dict], t0: float, t_end: float) -> list:
    """The paired criteria of a square-well law (`wetmd.paired`: Student-t intervals on
    seeds - 1 degrees of freedom, "differ" where one lies wholly beyond its tolerance):
    t0; T(t) over the run, the MD's samples at the event-driven ones' times [tau] (`t0` the
    theory's, the unit of where an excursion lies); past t0 (`t_end` > 1) PAST_CHECKS at
    t_end and the ruptures since t0. Statistics the energy books do not fix."""
    checks = [paired.check("t0", [m["t0"] / e["t0"] - 1.0 for m, e in zip(md, ed)], T0_TOLERANCE)]
    times = np.asarray(ed[0]["time"], dtype=float)
    ours = np.array([np.interp(times, m["time"], m["temperature"]) for m in md])
    theirs = np.array([np.interp(times, e["time"], e["temperature"]) for e in ed])
    use = (theirs > 0).all(axis=0)
    checks += paired.series_checks("T", ours[:, use], theirs[:, use], times[use] / t0, T_SERIES_TOLERANCE,
                                   2 * T_SERIES_TOLERANCE)
    if t_end > 1.0:
        for stat, name in PAST_CHECKS.items():
            checks.append(paired.check(f"{name} at {t_end:g} t0",
                                       [m["past"][stat] / e["past"][stat] - 1.0 for m, e in zip(md, ed)],
                                       PAST_TOLERANCE))
        checks.append(paired.check("ruptures since t0", [m["ruptures_since_t0"] / e["ruptures_since_t0"] - 1.0
                                                         for m, e in zip(md, ed)], PAST_TOLERANCE))
    return checks


def past_rows(md: list[dict], ed: list[dict]) -> dict:
    """The report keys of PAST_STATISTICS (null for runs to t0, or `md` None): each paired difference, with
    ``KEY_se`` its standard error, ``KEY_ed`` and ``KEY_ed_noise`` the event-driven value and
    seed noise, ``KEY_seeds`` the seeds where both runs define it."""
    keys = {}
    for stat, (key, relative) in PAST_STATISTICS.items():
        if md is None or md[0]["past"] is None:
            keys.update({key: None, f"{key}_se": None, f"{key}_ed": None, f"{key}_ed_noise": None, f"{key}_seeds": 0})
            continue
        # a statistic undefined in a run (D_f with too few clusters: NaN) leaves that seed's pair out
        pairs = [(m["past"][stat], e["past"][stat]) for m, e in zip(md, ed)
                 if np.isfinite(m["past"][stat]) and np.isfinite(e["past"][stat])]
        if not pairs:
            keys.update({key: None, f"{key}_se": None, f"{key}_ed": None, f"{key}_ed_noise": None, f"{key}_seeds": 0})
            continue
        d = study.paired_difference(*zip(*pairs), relative=relative)
        keys.update({key: d["difference"], f"{key}_se": d["paired_se"], f"{key}_ed": d["reference"],
                     f"{key}_ed_noise": d["reference_noise"], f"{key}_seeds": len(pairs)})
    return keys


def figure(rows: list[dict]):
    """t0 ratio and rupture difference against d_c, one line per (law, film)."""
    plt = study.pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    rows = [r for r in rows if not r["stopped"]]
    keys = sorted({(r["force_law"], r["film"], r["n_particles"]) for r in rows},
                  key=lambda k: (LAWS.index(k[0]), k[1], -k[2]))
    for law, film, n in keys:
        mine = sorted((r for r in rows if (r["force_law"], r["film"], r["n_particles"]) == (law, film, n)),
                      key=lambda r: r["rupture_distance"])
        dc = [r["rupture_distance"] for r in mine]
        past = mine[0]["t_end_t0"] > 1.0
        style = dict(color=f"C{LAWS.index(law)}", ls="-" if film == "thin" else "--", marker="s" if past else "o",
                     ms=3, mfc="none" if past else None, label=f"{law}, {film}, N = {n} to {mine[0]['t_end_t0']:g} t0")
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


def table(rows: list[dict]) -> list[str]:
    """The markdown table of the rows of one set: t0, ruptures, rms T; past t0 also T, bridges,
    clusters, D_f, coordination and T_rot / T_tr at t_end."""
    head = ("| law | film | d_c | t0 MD / ED | ruptures per particle, MD - ED (ED's) | rms T deviation | "
            "MD's energy error [dE / particle] | ")
    past = rows[0]["t_end_t0"] > 1.0
    if past:
        head += "".join(f"{key} | " for key, _ in PAST_STATISTICS.values())
    head += "MD / ED wall s | agrees |"
    columns = head.count("|") - 1
    lines = [head, "|" + " --- |" * columns]
    for r in rows:
        agrees = "reported" if r["agrees"] is None else "yes" if r["agrees"] else "NO"
        if r["stopped"]:  # its message in the first number's column, the rest empty
            cells = [r["force_law"], r["film"], f"{r['rupture_distance']}", f"stopped: {r['stopped']}",
                     *[""] * (columns - 5), agrees]
            lines.append("| " + " | ".join(cells) + " |")
            continue
        cells = [r["force_law"], r["film"], f"{r['rupture_distance']}",
                 f"{r['t0_md_over_ed']:.4f} +- {r['t0_md_over_ed_se']:.4f} [{r['t0_ed_noise']:.4f}]",
                 f"{r['ruptures_per_particle_diff']:+.3f} +- {r['ruptures_per_particle_diff_se']:.3f} "
                 f"({r['ruptures_per_particle_ed']:.2f} [{r['ruptures_ed_noise']:.3f}])", f"{r['rms_T_deviation']:.4f}",
                 f"{r['energy_error_per_particle']:+.4f}"]
        if past:
            cells += ["undefined" if r[key] is None else f"{r[key]:+.3g} +- {r[key + '_se']:.2g} "
                      f"[{r[key + '_ed_noise']:.2g}]" + ("" if r[key + "_seeds"] == r["seeds"] else
                                                         f" ({r[key + '_seeds']} seeds)")
                      for key, _ in PAST_STATISTICS.values()]
        cells += [f"{r['md_wall_s']:.0f} / {r['ed_wall_s']:.0f}", agrees]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", default=",".join(SETS), help=f"which of {', '.join(SETS)}")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--films", default="thin,thick", help="only these films of each set")
    parser.add_argument("--dc", default=None, help="only these d_c of each set (comma-separated)")
    parser.add_argument("--laws", default=",".join(LAWS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--cached", action="store_true",
                        help="run nothing: report the cases whose runs are all complete in the run cache")
    args = parser.parse_args(argv)
    sets = study.listed(parser, "--sets", args.sets, tuple(SETS))
    laws = study.listed(parser, "--laws", args.laws, LAWS)
    films = study.listed(parser, "--films", args.films, ("thin", "thick"))
    if args.seeds < 2:
        parser.error(f"--seeds {args.seeds}: at least 2 (the paired standard errors)")
    dcs, seeds = None if args.dc is None else [float(v) for v in args.dc.split(",")], list(range(1, args.seeds + 1))
    cases = [(name, n, t_end, film, dc) for name in sets for n, t_end, chosen in [SETS[name]]
             for film, dc in chosen if film in films and (dcs is None or dc in dcs)]
    # the event-driven runs first: the longest jobs, shared by every law
    jobs = [(n, film, dc, seed, t_end, law) for law in [None, *laws] for _, n, t_end, film, dc in cases
            for seed in seeds]
    if args.cached:
        from wetmd.runner import failure, is_complete

        jobs = [job for job in jobs if is_complete(run_path(*job[:4], job[5], job[4]), scene_of(*job))
                or failure(run_path(*job[:4], job[5], job[4]), scene_of(*job))]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = {(job[0], job[1], job[2], job[3], job[5]): result for job, result in pool.map(one, jobs)}
    made = study.provenance(__file__, argv)
    lines = ["# The full-MD cross-check: every bridge law against the event-driven square well", "",
             f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}. phi = 1.95 %, walls in z, "
             f"{args.seeds} seeds; every MD key but the law at its default. Paired over seeds (the same initial "
             "states): mean +- standard error [event-driven seed noise]."]
    rows = []
    for name in sets:
        n, t_end, _ = SETS[name]
        mine = [row(law, film, dc, n, t_end, runs, seeds, made["commit"]) for law in laws
                for set_name, _, _, film, dc in cases if set_name == name
                if all((n, film, dc, s, k) in runs for s in seeds for k in (None, law))]
        if mine:
            lines += ["", f"## {name}: N = {n}, to {t_end:g} t0", "", *table(mine)]
        rows += mine
    failed = [f"{r['force_law']} {r['film']} d_c = {r['rupture_distance']} N = {r['n_particles']}" for r in rows
              if r["force_law"] == CHECKED and r["agrees"] is False]
    line, status = study.verdict(failed, f" by the {CHECKED} law")
    lines += ["", f"Square-well laws, judged on paired Student-t {100 * paired.LEVEL:.0f} % intervals over the seeds "
                  f"(they differ where an interval lies wholly beyond its tolerance): t0 within "
                  f"{T0_TOLERANCE:.0%}; T(t) over the run, its mean within {T_SERIES_TOLERANCE:.0%} and its largest "
                  f"excursion within {2 * T_SERIES_TOLERANCE:.0%}; past t0 also T, bridges per particle, the "
                  f"largest cluster's coordination and the ruptures since t0, each within {PAST_TOLERANCE:.0%} at "
                  f"t_end. The ruptures since t = 0 are reported, not judged: the energy books fix them. Past t0 the "
                  f"table's statistics are at t_end (relative: T, cluster count, mean mass; absolute: the rest); D_f "
                  f"pools the snapshots from {FRACTAL_FROM:g} t0 on. {line}"]
    study.write_report(HERE, "report", [{**r, "scene": scene_of(r["n_particles"], r["film"], r["rupture_distance"], 1,
                                                                 r["t_end_t0"], r["force_law"]).to_dict()}
                                        for r in rows], lines, {"full_md.png": figure(rows)})
    return status


if __name__ == "__main__":
    raise SystemExit(main())
