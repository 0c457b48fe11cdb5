"""Long stress runs of the MD: elastic energy drift over 10^6 steps (float32, float64),
bound dimers (each force law) and bridged clusters that must not rupture spuriously, and
float32 in large boxes.

    python validation/stress/run.py drift [--steps 1000000] [--n 1000]
    python validation/stress/run.py dimers [--steps 1000000]
    python validation/stress/run.py clusters [--steps 1000000]
    python validation/stress/run.py large-box [--steps 20000]
    python validation/stress/run.py shell-steps      (head-on ruptures: error against speed, dt, film)
    (each also [--device cuda] [--out DIR])

Writes STUDY.json (the result, its provenance and verdict) to --out. Verdicts (exit status
1 on a failure): drift, the float64 gas's energy within DRIFT_TOLERANCE of its start at
every point; dimers, no bound pair ruptured; clusters, no rupture and no bridge lost. The
large boxes and the shell steps are measurements (no tolerance).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from wetmd.kernels.bridge_laws import LAWS

from wetmd import study
from wetmd.initial import fcc_cluster, initial_state
from wetmd.md import MDEngine
from wetmd.md.model import MDModel
from wetmd.scene import Scene
from wetmd.state import State

HERE = Path(__file__).parent
DRIFT_TOLERANCE = 1e-3
"""Largest |E / E_0 - 1| of the elastic float64 gas at any of the ten points (measured:
5.3e-4 at most, the contacts in progress, no trend)."""


def elastic_run(n: int, precision: str, device: str, steps: int, temperature: float = 45.0):
    """A dry gas (dE = 0) over `steps` steps: the engine and (step, E / E_0 - 1) at ten points."""
    scene = Scene.from_dict({"system": {"n_particles": n, "temperature": temperature},
                             "capillary": {"rupture_energy": 0.0}, "run": {"t_unit": "time"},
                             "md": {"precision": precision, "device": device}})
    state = initial_state(scene)
    engine = MDEngine(scene, state)
    e0 = state.kinetic_energy()
    series = []
    for k in range(1, 11):
        engine.advance_to(k * steps / 10 * MDModel.of(scene).dt)
        obs = engine.observables()
        series.append((engine.step, (obs["kinetic_energy"] + obs["potential_energy"]) / e0 - 1))
        print(n, precision, series[-1], flush=True)
    return engine, series


def drift(steps: int, device: str, n: int) -> dict:
    out = {}
    for precision in ("float64", "float32"):
        engine, series = elastic_run(n, precision, device, steps)
        out[precision] = {"steps": engine.step, "relative_energy_error": series, "wall_s": engine.wall_time,
                          "max_abs": float(np.max(np.abs([e for _, e in series])))}
    return out


def dimers(steps: int, device: str) -> dict:
    out = {}
    for law in LAWS:
        scene = Scene.from_dict({"system": {"n_particles": 2, "volume_fraction": 0.0005, "boundaries": "periodic"},
                                 "run": {"t_unit": "time"}, "md": {"force_law": law, "device": device}})
        c = scene.box_length / 2
        speed = 1.5  # mu v^2 / 2 = 0.5625 dE: bound
        state = State(np.array([[c - 0.505, c, c], [c + 0.505, c, c]]),
                      np.array([[speed / 2, 0, 0], [-speed / 2, 0, 0]]), scene.box_length)
        engine = MDEngine(scene, state)
        e0 = state.kinetic_energy()
        deviations, ruptures = [], 0
        for k in range(1, 21):
            engine.advance_to(k * steps / 20 * MDModel.of(scene).dt)
            obs = engine.observables()
            deviations.append(obs["kinetic_energy"] + obs["potential_energy"] - e0)
            ruptures = obs["rupture_count"]
        out[law] = {"steps": engine.step, "time": engine.time, "ruptures": ruptures,
                    "max_energy_deviation_dE": float(np.max(np.abs(deviations))),
                    "final_energy_deviation_dE": float(deviations[-1]), "wall_s": engine.wall_time}
        print(law, out[law], flush=True)
    return out


def clusters(steps: int, device: str) -> dict:
    """FCC balls of 13, 55 and 177 particles, every nearest-neighbour pair bridged at 1.02 d,
    in the force-free part of the default law's well (d < r < d_c), 0.5 dE of kinetic
    energy in all: no bridge can rupture (one rupture needs dE), so any rupture is an
    integrator error."""
    out = {}
    for film in ("thin", "thick"):
        for radius in (1.1, 2.1, 3.1):
            cluster = fcc_cluster(40.0, radius, 1.02, 0.5, np.random.default_rng(7))
            scene = Scene.from_dict({
                "system": {"n_particles": cluster.n_particles, "boundaries": "periodic",
                           "volume_fraction": cluster.n_particles * np.pi / 6 / 40.0**3},
                "capillary": {"film": film}, "run": {"t_unit": "time"}, "md": {"device": device},
            })
            cluster = fcc_cluster(scene.box_length, radius, 1.02, 0.5, np.random.default_rng(7))
            engine = MDEngine(scene, cluster)
            e0 = cluster.kinetic_energy() + engine.observables()["potential_energy"]
            deviations, fewest_bridges = [], len(cluster.bridges)
            for k in range(1, 21):
                engine.advance_to(k * steps / 20 * MDModel.of(scene).dt)
                obs = engine.observables()
                deviations.append(obs["kinetic_energy"] + obs["potential_energy"] - e0)
                fewest_bridges = min(fewest_bridges, obs["bridge_count"])
            key = f"{film}_{cluster.n_particles}"
            out[key] = {"particles": cluster.n_particles, "initial_bridges": len(cluster.bridges),
                        "fewest_bridges_at_samples": fewest_bridges, "ruptures": obs["rupture_count"],
                        "steps": engine.step, "max_energy_deviation_dE": float(np.max(np.abs(deviations))),
                        "final_energy_deviation_dE": float(deviations[-1]), "wall_s": engine.wall_time}
            print(key, out[key], flush=True)
    return out


def large_box(steps: int, device: str) -> dict:
    """Elastic gas at T = 1 dE (slow: steps move particles by ~2e-4 d) in a small box
    (N = 1000, L = 30) and a large one (N = 10^5, L = 139): float32 resolves positions to
    6e-8 L, so its energy error grows with L; float64 is the reference."""
    out = {}
    for n in (1000, 100_000):
        for precision in ("float64", "float32"):
            engine, series = elastic_run(n, precision, device, steps, temperature=1.0)
            errors = [e for _, e in series]
            length = engine.box.length
            out[f"{precision}_{n}"] = {
                "n": n, "box_length": length, "precision": precision, "steps": engine.step,
                "relative_energy_error": errors, "max_abs": float(np.max(np.abs(errors))),
                "position_resolution_d": float(np.spacing(np.float32(length) if precision == "float32" else length)),
                "wall_s": engine.wall_time,
            }
    return out


def shell_steps(steps: int, device: str) -> dict:
    """Energy lost per rupture minus dE [dE] of head-on pairs, shell law, against the impact
    speed, dt = t_c / fraction and the film (thin: w = 0.02, thick: w = 0.01), beside the
    number of steps the pair takes to cross the shell (`steps` unused)."""
    from wetmd.bench import rupture_error

    rows = []
    for speed in (2.3, 4.4, 8.3, 12.0, 16.0, 24.0):
        for fraction in (30, 60, 120):
            for film in ("thin", "thick"):
                row = rupture_error(fractions=(fraction,), laws=("shell",), films=(film,), speeds=(speed,),
                                    announce=None)[0]
                scene = Scene.from_dict({"capillary": {"film": film}, "md": {"force_law": "shell"}})
                width = MDModel.of(scene).shell_width
                rows.append({"film": film, "speed": speed, "dt_fraction": fraction, "shell_width": width,
                             "steps_in_shell": width / (speed * row["dt"]), "error_dE": row["max_error_dE"]})
                print(rows[-1], flush=True)
    return {"rows": rows}


STUDIES = {"drift": drift, "dimers": dimers, "clusters": clusters, "large-box": large_box, "shell-steps": shell_steps}


def failures(name: str, result: dict) -> list[str]:
    """The checks of study `name` that `result` fails (none for the measurements)."""
    if name == "drift":
        return [] if result["float64"]["max_abs"] <= DRIFT_TOLERANCE else ["float64 energy drift"]
    if name == "dimers":
        return [f"{law}: {r['ruptures']} ruptures of a bound pair" for law, r in result.items() if r["ruptures"]]
    if name == "clusters":
        return [f"{key}: {r['ruptures']} ruptures, {r['initial_bridges'] - r['fewest_bridges_at_samples']} bridges "
                "lost" for key, r in result.items()
                if r["ruptures"] or r["fewest_bridges_at_samples"] < r["initial_bridges"]]
    return []


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", choices=list(STUDIES))
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--n", type=int, default=1000, help="particles (drift only)")
    parser.add_argument("--device", default="cpu", help="Warp device: cpu or cuda")
    parser.add_argument("--out", default=str(HERE), help="folder of the JSON result")
    args = parser.parse_args(argv)
    extra = {"n": args.n} if args.study == "drift" else {}
    result = STUDIES[args.study](args.steps, args.device, **extra)
    failed = failures(args.study, result)
    line, status = study.verdict(failed)
    made = study.provenance(__file__, argv)
    study.write_report(args.out, args.study, {**made, **result, "failed": failed},
                       [f"`{made['command']}`; commit {made['commit']}, wetmd {made['version']}: {line}"])
    return status


if __name__ == "__main__":
    raise SystemExit(main())
