"""MD against the event-driven reference from the same initial states: numbers, figures, verdict.

For each seed the scene's initial state is built once and both engines run from it.
Curves are compared on the scene's sample times (MD samples fall on the nearest step;
they are interpolated onto the schedule). Per time: the relative deviation of the
seed-averaged T_md from T_ed, and the seed-to-seed spread of T_ed (the noise band),
so a systematic error can be told from noise.

Verdict, over the compared window t < min(2 t0, t_end):

* t0, fitted per seed to the early law on t <= t0 / 2: the engines agree if
  |<t0_md> / <t0_ed> - 1| <= t0_tolerance + 3 s_t0 / sqrt(seeds), s_t0 the relative
  seed-to-seed spread of the event-driven fits (skipped, and said, where the run is
  too short to fit t0);
* T: max |<T_md> / <T_ed> - 1| <= tolerance + 3 s_T / sqrt(seeds), s_T the largest
  relative spread of T_ed in the window.

Both tolerances are 3 % by default: the MD's soft cores and finite shell shift
rupture times a little (and with ``md.thick_shell = "inside"`` the thick film forms
bridges at d_c - w rather than d_c).
With one seed the noise is unknown: the report says so and gives no verdict
(``verdict`` is None), rather than a false alarm.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .analysis.cooling import early_law, fit_t0
from .analysis.run import analyze_run
from .initial import initial_state
from .io.h5md import EXTENSION, RunFile
from .plotting import FigureLog, pyplot
from .runner import is_complete, run_to_file
from .scene import Scene

ENGINE_ORDER = ("ed", "md")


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

    times = np.asarray(scene.sample_times())
    t0 = scene.t0
    t_init = scene["system"]["temperature"]
    data = {e: [_series(p, times) for p in paths[e]] for e in ENGINE_ORDER}
    temps = {e: np.array([d["temperature"] for d in data[e]]) for e in ENGINE_ORDER}
    mean = {e: temps[e].mean(axis=0) for e in ENGINE_ORDER}
    window_end = min(2 * t0, times[-1])
    window = (times <= window_end) & (mean["ed"] > 0)
    deviation = mean["md"][window] / mean["ed"][window] - 1.0
    noise = temps["ed"].std(axis=0, ddof=1)[window] / mean["ed"][window] if seeds > 1 else None
    max_dev = float(np.max(np.abs(deviation)))
    noise_max = float(np.max(noise)) if noise is not None else None
    fits = {e: _t0_fits(times, temps[e], t_init, t0) for e in ENGINE_ORDER}
    t0_mean = {e: float(np.mean(fits[e])) if fits[e] else None for e in ENGINE_ORDER}
    t0_dev = t0_mean["md"] / t0_mean["ed"] - 1.0 if t0_mean["md"] and t0_mean["ed"] else None
    t0_noise = float(np.std(fits["ed"], ddof=1) / t0_mean["ed"]) if seeds > 1 and t0_dev is not None else None
    checks = {"T": _check(max_dev, tolerance, noise_max, seeds)}
    if t0_dev is not None:
        checks["t0"] = _check(abs(t0_dev), t0_tolerance, t0_noise, seeds)
    verdict, reason = _verdict(checks, seeds)
    clusters = {e: [analyze_run(p, starts=10) for p in paths[e]] for e in ENGINE_ORDER}
    result = {
        "scene": scene.to_dict(), "seeds": seeds, "t0_theory": t0, "t0_ed": t0_mean["ed"], "t0_md": t0_mean["md"],
        "t0_fits": fits, "rel_dev_t0": t0_dev, "noise_rel_t0": t0_noise, "t0_tolerance": t0_tolerance,
        "allowed_rel_dev_t0": checks["t0"]["allowed"] if "t0" in checks else None,
        "window_end_over_t0": window_end / t0,
        "max_rel_dev_T": max_dev, "noise_rel_T": noise_max, "tolerance": tolerance,
        "allowed_rel_dev_T": checks["T"]["allowed"], "verdict": verdict, "verdict_reason": reason,
        "wall_time_s": {e: [d["wall_time"] for d in data[e]] for e in ENGINE_ORDER},
        "energy_error_max": {e: float(max(np.abs(d["energy_error"]).max() for d in data[e])) for e in ENGINE_ORDER},
        "ruptures_final": {e: [float(d["rupture_count"][-1]) for d in data[e]] for e in ENGINE_ORDER},
        "time": times.tolist(), "T_over_T0": {e: (mean[e] / t_init).tolist() for e in ENGINE_ORDER},
        "runs": {e: [str(p) for p in paths[e]] for e in ENGINE_ORDER},
    }
    (out / "comparison.json").write_text(json.dumps(result, indent=1) + "\n")
    figures = _figures(out, times, t0, t_init, temps, data, clusters, window, deviation, noise)
    _report(out, result, figures)
    return result


def _t0_fits(times, temperatures, t_init: float, t0: float) -> list[float]:
    """t0 fitted to each seed's T(t) on t <= t0 / 2; empty if the runs are too short to fit."""
    try:
        return [fit_t0(times, curve, t_init, 0.5 * t0) for curve in temperatures]
    except ValueError:
        return []


def _check(deviation: float, tolerance: float, noise: float | None, seeds: int) -> dict:
    """One criterion: `deviation` against `tolerance` + 3 `noise` / sqrt(seeds) (None: noise unknown)."""
    allowed = tolerance + 3 * noise / math.sqrt(seeds) if noise is not None else None
    return {"deviation": deviation, "allowed": allowed, "ok": None if allowed is None else deviation <= allowed}


def _verdict(checks: dict, seeds: int) -> tuple[str | None, str]:
    """('agree' | 'differ' | None, why) from the criteria."""
    if seeds < 2:
        return None, "no verdict: with one seed the seed-to-seed noise is unknown (use --seeds 2 or more)"
    failed = [name for name, check in checks.items() if not check["ok"]]
    judged = " and ".join(checks)
    if failed:
        return "differ", f"{' and '.join(failed)} beyond tolerance + noise"
    reason = f"{judged} within tolerance + noise"
    if "t0" not in checks:
        reason += " (t0 not judged: the runs are too short to fit it)"
    return "agree", reason


def verdict_line(result: dict) -> str:
    """One line for the console: the verdict, why, and the deviations against what is allowed."""
    def part(name, dev, allowed):
        if dev is None:
            return None
        limit = "noise unknown" if allowed is None else f"allowed {allowed:.3g}"
        return f"{name} {dev:+.3g} ({limit})"

    parts = [part("t0", result["rel_dev_t0"], result["allowed_rel_dev_t0"]),
             part("max T", result["max_rel_dev_T"], result["allowed_rel_dev_T"])]
    head = result["verdict"] or "no verdict"
    return f"{head}: {result['verdict_reason']}; relative deviations " + ", ".join(p for p in parts if p)


def _figures(out, times, t0, t_init, temps, data, clusters, window, deviation, noise):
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

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x[window], deviation, "C3-", label=r"$\langle T_{md}\rangle / \langle T_{ed}\rangle - 1$")
    if noise is not None:
        ax.fill_between(x[window], -noise, noise, color="0.8", label="seed-to-seed spread of T_ed")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(r"$t/t_0$")
    ax.set_ylabel("relative deviation of T")
    ax.legend(fontsize=8)
    band = ("the grey band is the relative seed-to-seed spread of T_ed" if noise is not None
            else "no noise band: one seed, the seed-to-seed spread is unknown")
    log.save(fig, "deviation.png", f"Relative deviation of the seed-averaged T, MD against ED ({band})")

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
            st = np.asarray(summary["snapshot_time"]) / t0
            axes[0].semilogy(st, summary["cluster_mass_mean"], "o-", color=colours[e], ms=3, label=label)
            axes[1].plot(st, summary["largest_cluster_fraction"], "o-", color=colours[e], ms=3, label=label)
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

    def noise(v):
        return "unknown (one seed)" if v is None and result["seeds"] < 2 else fmt(v)

    walls = {e: sum(result["wall_time_s"][e]) for e in ENGINE_ORDER}
    window = f"t <= {result['window_end_over_t0']:.3g} t0"
    lines = [
        "# MD against event-driven", "",
        f"Scene: N = {result['scene']['system'].get('n_particles')}, film = {result['scene']['capillary'].get('film')}, "
        f"{result['seeds']} seed(s); compared over {window}.", "",
        "| quantity | value |", "| --- | --- |",
        f"| verdict | **{result['verdict'] or 'none'}**: {result['verdict_reason']} |",
        f"| t0 theory / ED fit / MD fit (seed means, fits on t <= t0/2) | {fmt(result['t0_theory'])} / "
        f"{fmt(result['t0_ed'])} / {fmt(result['t0_md'])} |",
        f"| relative deviation of t0 | {fmt(result['rel_dev_t0'])} |",
        f"| seed-to-seed noise of t0 (relative) | {noise(result['noise_rel_t0'])} |",
        f"| allowed for t0: t0 tolerance + 3 noise / sqrt(seeds) | {fmt(result['allowed_rel_dev_t0'])} |",
        f"| max relative deviation of T ({window}) | {fmt(result['max_rel_dev_T'])} |",
        f"| seed-to-seed noise of T (max, relative) | {noise(result['noise_rel_T'])} |",
        f"| allowed for T: tolerance + 3 noise / sqrt(seeds) | {fmt(result['allowed_rel_dev_T'])} |",
        f"| max energy-balance error ED / MD | {fmt(result['energy_error_max']['ed'])} / "
        f"{fmt(result['energy_error_max']['md'])} |",
        f"| wall time ED / MD [s] | {walls['ed']:.1f} / {walls['md']:.1f} |", "",
    ]
    lines += figures.markdown()
    (out / "report.md").write_text("\n".join(lines))
