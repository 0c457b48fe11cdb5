"""MD against the event-driven reference from the same initial states: numbers, figures, verdict.

For each seed the scene's initial state is built once and both engines run from it.
Curves are compared on the scene's sample times (MD samples fall on the nearest step;
they are interpolated onto the schedule).

The verdict judges paired differences (`wetmd.paired`): for seed k, d_k(t) =
T_md,k(t) / T_ed,k(t) - 1 over the compared window t <= min(2 t0, t_end), and
r_k = t0_md,k / t0_ed,k - 1 of the early-law fits on t <= t0 / 2. The seeds' common
scatter cancels in them; each criterion takes the Student-t 95 % interval on seeds - 1
degrees of freedom and says "differ" when it lies wholly beyond its tolerance:

* T, the window's mean deviation (each seed's time-mean T_md over its time-mean T_ed,
  less 1: the hot early samples weigh most, where the pairs' noise is least), against
  `tolerance` (3 % by default);
* T, the largest excursion: over the samples, |mean_k d_k(t)| less that sample's own
  interval half-width, against twice `tolerance`;
* t0, the mean of r_k, against `t0_tolerance` (3 %), where the runs reach t0 / 2.

The tolerances allow what the MD's soft cores and finite time step shift (and with
``md.thick_shell = "inside"`` the thick film forms bridges at d_c - w rather than d_c).
With one seed there is no interval: the report says so and gives no verdict
(``verdict`` is None), rather than a false alarm.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import paired
from .analysis.cooling import early_law, fit_t0
from .analysis.run import analyze_run
from .initial import initial_state
from .io.h5md import EXTENSION, RunFile
from .plotting import FigureLog, pyplot
from .runner import is_complete, run_to_file
from .scene import Scene

ENGINE_ORDER = ("ed", "md")
EXCURSION_FACTOR = 2.0
"""The largest excursion of T is allowed this many times the tolerance of its mean."""


def _series(path: Path, times: np.ndarray) -> dict:
    with RunFile(path) as run:
        out = {}
        for name in ("temperature", "rupture_count", "bridge_count", "energy_error"):
            t, v = run.observable(name)
            out[name] = np.interp(times, t, v.astype(float))
        out["wall_time"] = float(run.metadata.get("wall_time", float("nan")))
    return out


def compare(scene: Scene, seeds: int, out_dir: str | Path, tolerance: float = 0.03, t0_tolerance: float = 0.03,
            progress: bool = False, announce=None) -> dict:
    """Run both engines for `seeds` seeds into `out_dir`/runs and write the report; returns comparison.json."""
    if seeds < 1:
        raise ValueError(f"--seeds {seeds}: allowed is an integer >= 1")
    for name, value in (("--tolerance", tolerance), ("--t0-tolerance", t0_tolerance)):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} {value}: allowed is a finite relative deviation >= 0")
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    base_seed = scene["system"]["seed"]
    paths = {e: [] for e in ENGINE_ORDER}
    for k in range(seeds):
        seeded = scene.replace(system={"seed": base_seed + k})
        state = initial_state(seeded)
        for engine in ENGINE_ORDER:
            path = out / "runs" / f"seed{base_seed + k}-{engine}{EXTENSION}"
            if not is_complete(path, seeded):
                run_to_file(seeded, engine, path, state, progress=progress, overwrite=True, announce=announce)
            paths[engine].append(path)
    result, figures = judge(scene, paths, out, tolerance, t0_tolerance)
    _report(out, result, figures)
    return result


def judge(scene: Scene, paths: dict, out: Path, tolerance: float = 0.03, t0_tolerance: float = 0.03):
    """The comparison of the paired run files `paths` ({"ed": [...], "md": [...]}, seed by
    seed from the same initial states): comparison.json and the figures in `out`; returns
    (the comparison, the figures' log)."""
    times = np.asarray(scene.sample_times())
    t0 = scene.t0
    t_init = scene["system"]["temperature"]
    seeds = len(paths["ed"])
    data = {e: [_series(p, times) for p in paths[e]] for e in ENGINE_ORDER}
    temps = {e: np.array([d["temperature"] for d in data[e]]) for e in ENGINE_ORDER}
    mean = {e: temps[e].mean(axis=0) for e in ENGINE_ORDER}
    window_end = min(2 * t0, times[-1])
    window = (times <= window_end) & (temps["ed"] > 0).all(axis=0)
    differences = temps["md"][:, window] / temps["ed"][:, window] - 1.0
    checks = paired.series_checks("T", temps["md"][:, window], temps["ed"][:, window], times[window] / t0, tolerance,
                                  EXCURSION_FACTOR * tolerance)
    fits = {e: _t0_fits(times, temps[e], t_init, t0) for e in ENGINE_ORDER}
    if fits["ed"] and fits["md"]:
        checks.append(paired.check("t0", np.array(fits["md"]) / np.array(fits["ed"]) - 1.0, t0_tolerance))
    verdict, reason = paired.verdict(checks)
    if verdict and not (fits["ed"] and fits["md"]):
        reason += " (t0 not judged: the runs are too short to fit it)"
    clusters = {e: [analyze_run(p, starts=10) for p in paths[e]] for e in ENGINE_ORDER}
    t0_mean = {e: float(np.mean(fits[e])) if fits[e] else None for e in ENGINE_ORDER}
    result = {
        "scene": scene.to_dict(), "seeds": seeds, "t0_theory": t0, "t0_ed": t0_mean["ed"], "t0_md": t0_mean["md"],
        "t0_fits": fits, "tolerance": tolerance, "t0_tolerance": t0_tolerance,
        "excursion_tolerance": EXCURSION_FACTOR * tolerance, "window_end_over_t0": window_end / t0,
        "checks": [c.to_dict() for c in checks], "verdict": verdict, "verdict_reason": reason,
        "wall_time_s": {e: [d["wall_time"] for d in data[e]] for e in ENGINE_ORDER},
        "energy_error_max": {e: float(max(np.abs(d["energy_error"]).max() for d in data[e])) for e in ENGINE_ORDER},
        "ruptures_final": {e: [float(d["rupture_count"][-1]) for d in data[e]] for e in ENGINE_ORDER},
        "time": times.tolist(), "T_over_T0": {e: (mean[e] / t_init).tolist() for e in ENGINE_ORDER},
        "runs": {e: [str(p) for p in paths[e]] for e in ENGINE_ORDER},
    }
    (out / "comparison.json").write_text(json.dumps(result, indent=1) + "\n")
    figures = _figures(out, times, t0, t_init, temps, data, clusters, window, differences)
    return result, figures


def _t0_fits(times, temperatures, t_init: float, t0: float) -> list[float]:
    """t0 fitted to each seed's T(t) on t <= t0 / 2; empty if the runs are too short to fit."""
    try:
        return [fit_t0(times, curve, t_init, 0.5 * t0) for curve in temperatures]
    except ValueError:
        return []


def verdict_line(result: dict) -> str:
    """One line for the console: the verdict, why, and each criterion's mean and interval."""
    checks = "; ".join(paired.PairedCheck.from_dict(c).line() for c in result["checks"])
    return f"{result['verdict'] or 'no verdict'}: {checks}"


def _figures(out, times, t0, t_init, temps, data, clusters, window, differences):
    plt = pyplot()
    log = FigureLog(out)
    x = times / t0
    colours = {"ed": "C0", "md": "C3"}

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, logscale in zip(axes, (False, True)):
        for e in ENGINE_ORDER:
            for k, curve in enumerate(temps[e]):
                ax.plot(x, curve / t_init, color=colours[e], lw=1, alpha=0.8, label=e if k == 0 else None)
        grid = np.linspace(0, min(1, x.max()), 200)
        ax.plot(grid, early_law(grid, 1.0, 1.0), "k--", lw=0.8, label="T0 (1 - t/t0)^2")
        ax.set_xlabel(r"$t/t_0$")
        ax.set_ylabel(r"$T/T_0$")
        if logscale:
            ax.set_yscale("log")
            ax.set_ylim(max(1e-4, temps["ed"].min() / t_init / 2), 1.5)
        ax.legend(fontsize=8)
    log.save(fig, "cooling.png", "T(t)/T0 of both engines and the early law")

    seeds = len(differences)
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, d in enumerate(differences):
        ax.plot(x[window], d, "C3-", lw=0.5, alpha=0.5, label="each seed: T_md / T_ed - 1" if k == 0 else None)
    mean, half = paired.sample_intervals(differences)
    ax.plot(x[window], mean, "C3-", lw=1.5, label="mean over seeds")
    if seeds > 1:
        ax.fill_between(x[window], mean - half, mean + half, color="C3", alpha=0.2, lw=0,
                        label=f"its {100 * paired.LEVEL:.0f} % interval (Student t, {seeds - 1} dof)")
        spread = temps["ed"][:, window].std(axis=0, ddof=1) / temps["ed"][:, window].mean(axis=0)
        ax.fill_between(x[window], -spread, spread, color="0.85", lw=0, zorder=0,
                        label="seed-to-seed spread of T_ed")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(r"$t/t_0$")
    ax.set_ylabel("relative deviation of T, paired")
    ax.legend(fontsize=7)
    band = ("the red band is the paired 95 % interval, the grey one the event-driven seeds' own scatter: pairing "
            "cancels that scatter while the two engines' trajectories stay close, and the pairs scatter like "
            "independent runs once they have parted" if seeds > 1 else "no interval: one seed")
    log.save(fig, "deviation.png", f"Paired relative deviation of T, MD against ED from the same initial states ({band})")

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for e in ENGINE_ORDER:
        for k, d in enumerate(data[e]):
            label = e if k == 0 else None
            axes[0].plot(x, d["rupture_count"], color=colours[e], label=label)
            axes[1].plot(x, d["bridge_count"], color=colours[e], label=label)
    axes[0].set_ylabel("ruptures")
    axes[1].set_ylabel("bridges")
    for ax in axes:
        ax.set_xlabel(r"$t/t_0$")
        ax.legend(fontsize=8)
    log.save(fig, "counts.png", "Rupture and bridge counts")

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for e in ENGINE_ORDER:
        for k, summary in enumerate(clusters[e]):
            label = e if k == 0 else None
            st = summary.snapshot_time / t0
            axes[0].semilogy(st, summary.series.cluster_mass_mean, "o-", color=colours[e], ms=3, label=label)
            axes[1].plot(st, summary.series.largest_cluster_fraction, "o-", color=colours[e], ms=3, label=label)
    from matplotlib.ticker import FuncFormatter, NullFormatter

    axes[0].set_ylabel(r"mean cluster mass $\bar m$")
    axes[0].yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))  # not 1.002x10^0
    axes[0].yaxis.set_minor_formatter(NullFormatter())
    axes[1].set_ylabel("largest cluster fraction")
    for ax in axes:
        ax.set_xlabel(r"$t/t_0$")
        ax.legend(fontsize=8)
    log.save(fig, "clusters.png", "Mean cluster mass (left) and the largest cluster's share of the particles "
             "(right) per snapshot, both engines")
    return log


def _report(out: Path, result: dict, figures) -> None:
    def fmt(v):
        return "-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))

    walls = {e: sum(result["wall_time_s"][e]) for e in ENGINE_ORDER}
    window = f"t <= {result['window_end_over_t0']:.3g} t0"
    lines = [
        "# MD against event-driven", "",
        f"Scene: N = {result['scene']['system'].get('n_particles')}, film = {result['scene']['capillary'].get('film')}, "
        f"{result['seeds']} seed(s), both engines from each seed's initial state; compared over {window}.", "",
        f"**Verdict: {result['verdict'] or 'none'}** ({result['verdict_reason']}).", "",
        "Paired differences, MD against event-driven, seed by seed; each interval is Student's t at 95 % on "
        f"{result['seeds'] - 1} degrees of freedom; a criterion differs when its interval lies wholly beyond its "
        "tolerance.", "",
        "| criterion | mean | 95 % interval | tolerance | verdict |", "| --- | --- | --- | --- | --- |",
    ]
    for c in result["checks"]:
        low, high = c["interval"]
        where = f" (at {c['where_t0']:.3g} t0)" if c["where_t0"] is not None else ""
        interval = f"[{low:+.4f}, {high:+.4f}]" if math.isfinite(low) else "none (one seed)"
        verdict = {True: "agree", False: "differ", None: "-"}[c["ok"]]
        lines.append(f"| {c['name']}{where} | {c['mean']:+.4f} | {interval} | {c['tolerance']:.3g} | {verdict} |")
    lines += [
        "", "| quantity | value |", "| --- | --- |",
        f"| t0 theory / ED fit / MD fit (seed means, fits on t <= t0/2) | {fmt(result['t0_theory'])} / "
        f"{fmt(result['t0_ed'])} / {fmt(result['t0_md'])} |",
        f"| max energy-balance error ED / MD | {fmt(result['energy_error_max']['ed'])} / "
        f"{fmt(result['energy_error_max']['md'])} |",
        f"| wall time ED / MD [s] | {walls['ed']:.1f} / {walls['md']:.1f} |", "",
    ]
    lines += figures.markdown()
    (out / "report.md").write_text("\n".join(lines))
