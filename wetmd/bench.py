"""Benchmarks: MD throughput per kernel variant, two-body error against dt, event-driven speed.

Every figure is a ratio or a rate measured side by side in one process: variants are
timed in alternating blocks, so they share the machine's load (these machines are
shared and noisy). Results go to ``bench.json`` and ``bench.md``.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import numpy as np

from .scene import Scene

VARIANTS = {
    "wet": {},
    "wet_thick": {"capillary": {"film": "thick"}},
    "dry": {"capillary": {"rupture_energy": 0.0}},
    # the floor of this design: core force only, no walls, no bridges
    "bare": {"capillary": {"rupture_energy": 0.0}, "system": {"boundaries": "periodic"}},
    # a skin of 0.001 d is crossed in under a step: grid and list are rebuilt every step
    "wet_rebuild_every_step": {"md": {"skin": 0.001}},
}


def variant_scene(n: int, variant: str, precision: str = "float64", device: str = "cpu") -> Scene:
    """The phi = 1.95 % benchmark scene of `variant` with n particles."""
    data = {"system": {"n_particles": n}, "run": {"t_unit": "time"}, "md": {"precision": precision, "device": device}}
    for section, keys in VARIANTS[variant].items():
        data.setdefault(section, {}).update(keys)
    return Scene.from_dict(data)


def md_throughput(sizes, steps: int = 400, repeats: int = 3, precision: str = "float64", device: str = "cpu",
                  variants=tuple(VARIANTS), announce=print) -> list[dict]:
    """Particle-steps per second of each variant at each size (median of `repeats` blocks)."""
    from .initial import initial_state
    from .md import MDEngine

    rows = []
    for n in sizes:
        engines = {}
        for variant in variants:
            scene = variant_scene(n, variant, precision, device)
            engine = MDEngine(scene, initial_state(scene))
            for _ in range(20):  # compiled, caches warm
                engine.step_once()
            engines[variant] = engine
        rates = {v: [] for v in variants}
        for _ in range(repeats):
            for variant, engine in engines.items():
                start = time.perf_counter()
                for _ in range(steps):
                    engine.step_once()
                engine.wp.synchronize_device(engine.device)
                rates[variant].append(n * steps / (time.perf_counter() - start))
        row = {"n": n, **{f"{v}_particle_steps_per_s": statistics.median(r) for v, r in rates.items()}}
        split_engine = engines.get("wet") or next(iter(engines.values()))
        phases = split_engine.profile()
        for _ in range(steps):
            split_engine.step_once()
        split_engine.profile(False)
        total = sum(phases.values())
        row["wet_time_split"] = {phase: seconds / total for phase, seconds in phases.items()}
        base = row.get("bare_particle_steps_per_s")
        for v in variants:
            if base:
                row[f"{v}_over_bare"] = row[f"{v}_particle_steps_per_s"] / base
        if "wet_rebuild_every_step" in variants and "wet" in variants:
            row["verlet_list_gain"] = row["wet_particle_steps_per_s"] / row["wet_rebuild_every_step_particle_steps_per_s"]
            row["wet_steps_per_rebuild"] = engines["wet"].steps_taken / max(1, engines["wet"].rebuilds)
        rows.append(row)
        if announce:
            announce(json.dumps(row))
    return rows


def rupture_error(fractions=(15, 30, 60, 120), laws=("shell", "constant", "willett"), films=("thin", "thick"),
                  speeds=(2.3, 3.1, 4.4, 5.2, 6.7, 8.3), announce=print) -> list[dict]:
    """Two-body work-precision: |energy lost per rupture - dE| against dt = t_c / fraction.

    Head-on pairs at each speed; reports the mean and largest error [dE] and the wall
    time per unit simulated time of the pair (the cost side).
    """
    from .md import MDEngine
    from .state import State

    rows = []
    for film in films:
        for law in laws:
            for fraction in fractions:
                base = Scene.from_dict({
                    "system": {"n_particles": 2, "volume_fraction": 0.0005, "boundaries": "periodic"},
                    "capillary": {"film": film}, "run": {"t_unit": "time", "t_end": 1.0, "sample_interval": 1.0},
                    "md": {"force_law": law},
                })
                scene = base.replace(md={"dt": base.contact_time / fraction})
                errors, wall, simulated = [], 0.0, 0.0
                for speed in speeds:
                    c = scene.box_length / 2
                    x = np.array([[c - 0.51, c, c], [c + 0.51, c, c]])
                    v = np.array([[speed / 2, 0, 0], [-speed / 2, 0, 0]])
                    engine = MDEngine(scene, State(x, v, scene.box_length))
                    end = 4 * scene.contact_time + 0.25 / np.sqrt(speed**2 - 4.0)
                    start = time.perf_counter()
                    engine.advance_to(end)
                    wall += time.perf_counter() - start
                    simulated += end
                    lost = speed**2 / 4 - engine.state().kinetic_energy()
                    errors.append(abs(lost - scene.rupture_energy) / scene.rupture_energy)
                row = {"film": film, "law": law, "dt_fraction": fraction, "dt": scene.dt,
                       "mean_error_dE": float(np.mean(errors)), "max_error_dE": float(np.max(errors)),
                       "wall_s_per_time": wall / simulated}
                rows.append(row)
                if announce:
                    announce(json.dumps(row))
    return rows


def ed_throughput(sizes, t_end: float = 2.0, announce=print) -> list[dict]:
    """Events per second of the event-driven engine on the phi = 1.95 % gas, early phase."""
    from .ed import EventDrivenEngine
    from .initial import initial_state

    rows = []
    for n in sizes:
        scene = Scene.from_dict({"system": {"n_particles": n}})
        engine = EventDrivenEngine(scene, initial_state(scene))
        engine.advance_to(t_end)
        row = {"n": n, "events": engine.events, "events_per_s": engine.events / engine.wall_time,
               "wall_s_per_time": engine.wall_time / t_end}
        rows.append(row)
        if announce:
            announce(json.dumps(row))
    return rows


def write(out: str | Path, command: str, md_rows, error_rows, ed_rows) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(
        {"command": command, "md_throughput": md_rows, "rupture_error": error_rows, "ed_throughput": ed_rows},
        indent=1) + "\n")
    lines = ["# wetmd bench", "", f"Command: `{command}`", ""]
    if md_rows:
        variants = [k[: -len("_particle_steps_per_s")] for k in md_rows[0] if k.endswith("_particle_steps_per_s")]
        lines += ["## MD particle-steps per second [1e6]", "",
                  "| N | " + " | ".join(variants) + " | Verlet list gain |", "|" + " --- |" * (len(variants) + 2)]
        for row in md_rows:
            cells = [f"{row[f'{v}_particle_steps_per_s'] / 1e6:.2f}" for v in variants]
            lines.append(f"| {row['n']} | " + " | ".join(cells) + f" | {row.get('verlet_list_gain', float('nan')):.2f} |")
        lines += ["", "Time split of the wet step (fractions): "
                  + "; ".join(f"N = {r['n']}: " + ", ".join(f"{k} {v:.2f}" for k, v in r["wet_time_split"].items())
                              for r in md_rows), ""]
    if error_rows:
        lines += ["## Two-body rupture error against dt", "", "| film | law | dt = t_c / k | mean |error| [dE] | "
                  "max |error| [dE] | wall s per unit time |", "| --- | --- | --- | --- | --- | --- |"]
        lines += [f"| {r['film']} | {r['law']} | {r['dt_fraction']} | {r['mean_error_dE']:.2e} | "
                  f"{r['max_error_dE']:.2e} | {r['wall_s_per_time']:.3g} |" for r in error_rows]
        lines.append("")
    if ed_rows:
        lines += ["## Event-driven events per second (t < 2, dilute phase)", "", "| N | events/s |", "| --- | --- |"]
        lines += [f"| {r['n']} | {r['events_per_s']:.0f} |" for r in ed_rows]
        lines.append("")
    (out / "bench.md").write_text("\n".join(lines))
