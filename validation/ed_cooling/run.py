"""Event-driven cooling against the early law, and the engine's speed.

    python validation/ed_cooling/run.py [--n 4096] [--t-end 2.0] [--film thin]

Runs the event-driven engine on the paper's gas (phi = 1.95 %, T0 = 45, d_c = 1.07)
to t_end (in t0) and reports T(t)/T0 at t/t0 = 0.25, 0.5, 0.75, 1, 2 beside
(1 - t/t0)^2, events per second, and the wall time; writes report_FILM.json,
report_FILM.md and cooling_FILM.png (T/T0 against t/t0 with the law) next to this file.

Verdict (exit status 1 on a failure): T/T0 within EARLY_TOLERANCE of the early law at
t/t0 = 0.25 and 0.5 (where almost every collision ruptures a bridge, the law's
assumption; near t0 the law's T reaches 0 and the gas does not), E_kin + dE ruptures
conserved to 1e-9, and the engine's invariants clean (`validate`).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from wetmd import study
from wetmd.ed import EventDrivenEngine
from wetmd.initial import initial_state

MARKS = (0.25, 0.5, 0.75, 1.0, 2.0)
CHECKED = (0.25, 0.5)
"""[t0]: the marks where the early law must hold."""
EARLY_TOLERANCE = 0.02
"""Largest relative deviation of T/T0 from (1 - t/t0)^2 at the CHECKED marks."""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4096)
    parser.add_argument("--t-end", type=float, default=2.0, help="end time in t0")
    parser.add_argument("--film", default="thin", choices=["thin", "thick"])
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args(argv)
    scene = study.scene(system={"n_particles": args.n}, capillary={"film": args.film})
    engine = EventDrivenEngine(scene, initial_state(scene))
    t0 = scene.t0
    grid = sorted(set(np.round(np.linspace(0, args.t_end, 81), 6)) | {m for m in MARKS if m <= args.t_end})
    series = []
    start = time.perf_counter()
    for f in grid:
        engine.advance_to(f * t0)
        series.append({"t_over_t0": f, "T_over_T0": engine.state().temperature() / scene["system"]["temperature"],
                       "events": engine.events, "wall_s": time.perf_counter() - start,
                       "bridges": engine.observables()["bridge_count"]})
        print(json.dumps(series[-1]), flush=True)
    problems = engine.validate()
    marks = [{"t_over_t0": m, "measured": next(s["T_over_T0"] for s in series if s["t_over_t0"] == m),
              "early_law": max(0.0, 1 - m) ** 2} for m in MARKS if m <= args.t_end]
    for m in marks:
        m["relative_deviation"] = m["measured"] / m["early_law"] - 1 if m["early_law"] > 0 else None
    failures = [f"T/T0 at t/t0 = {m['t_over_t0']}: {m['relative_deviation']:+.2%} from the early law"
                for m in marks if m["t_over_t0"] in CHECKED and abs(m["relative_deviation"]) > EARLY_TOLERANCE]
    if abs(engine.energy_error()) > 1e-9:
        failures.append(f"energy balance {engine.energy_error():.2e}")
    failures += [f"validate: {p}" for p in problems]
    report = {
        **study.provenance(__file__, argv), "scene": scene.to_dict(), "verdict": "pass" if not failures else "fail", "failures": failures,
        "early_tolerance": EARLY_TOLERANCE, "n": args.n, "film": args.film, "t0": t0,
        "wall_time_s": time.perf_counter() - start, "events": engine.events,
        "events_per_s": engine.events / engine.wall_time, "ruptures": engine.rupture_count(),
        "energy_error": engine.energy_error(), "validate": problems, "marks": marks, "series": series,
    }
    lines = [f"# Event-driven cooling against the early law (N = {args.n}, {args.film} film)", "",
             f"`{report['command']}`; commit {report['commit']}, wetmd {report['version']}.", "",
             "| t / t0 | T / T0 | (1 - t/t0)^2 |", "| --- | --- | --- |"]
    lines += [f"| {m['t_over_t0']:g} | {m['measured']:.4f} | {m['early_law']:.4f} |" for m in marks]
    line, status = study.verdict(failures)
    lines += ["", f"events/s = {report['events_per_s']:.0f}, wall time = {report['wall_time_s']:.0f} s, "
                  f"validate: {problems}.", "",
              f"Checks: T/T0 within {EARLY_TOLERANCE:.0%} of the early law at t/t0 = "
              f"{', '.join(map(str, CHECKED))}, the energy books to 1e-9, `validate` clean. {line}"]
    study.write_report(args.out, f"report_{args.film}", report, lines, {f"cooling_{args.film}.png": plot(series, args)})
    return status


def plot(series, args):
    """T/T0 against t/t0 with the early law."""
    plt = study.pyplot()
    t = np.array([s["t_over_t0"] for s in series])
    temp = np.array([s["T_over_T0"] for s in series])
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.semilogy(t, temp, "o", ms=3, label=f"event-driven, N = {args.n}, {args.film} film")
    law = np.linspace(0, 1, 200)
    ax.semilogy(law, (1 - law) ** 2 + 1e-12, "-", label=r"$(1 - t/t_0)^2$")
    ax.set_xlabel(r"$t / t_0$")
    ax.set_ylabel(r"$T / T_0$")
    ax.set_ylim(max(temp.min() / 2, 1e-4), 1.2)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


if __name__ == "__main__":
    raise SystemExit(main())
