"""The run loop shared by both engines: sample, check, write, show progress.

An engine provides ``advance_to(t)``, ``observables()``, ``state()``, ``metadata()``,
``step``, ``time``, ``energy_tolerance`` and ``wall_time``; this module does the rest,
in this order at every sample time t (``scene.sample_times()``):

1. ``engine.advance_to(t)``;
2. observables, plus ``temperature`` = 2 E_kin / (3 N) and ``energy_error`` =
   (E_kin + E_pot + E_diss - E_0) / E_0 with E_0 the first sample's total;
3. the row written (and flushed), and a snapshot where t is a snapshot time;
4. the run stopped with `SimulationError` if the energy balance is broken beyond
   the engine's tolerance or a value is not finite; the file stays readable.
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import dataclass

from .io.h5md import H5MDWriter
from .scene import Scene


class SimulationError(RuntimeError):
    """A run that can no longer be trusted (NaN, energy balance broken, overlap, overflow)."""


@dataclass
class Summary:
    """What a finished run reports: final T over T0, counters, energy balance, wall time."""

    engine: str
    time: float
    temperature_ratio: float
    ruptures: int
    bridges: int
    energy_error: float
    wall_time: float
    steps: int

    def lines(self) -> list[str]:
        return [
            f"engine {self.engine}: t = {self.time:.6g}, {self.steps} {'events' if self.engine == 'ed' else 'steps'}"
            f" in {self.wall_time:.1f} s",
            f"T / T0 = {self.temperature_ratio:.6g}",
            f"ruptures = {self.ruptures}, bridges now = {self.bridges}",
            f"energy balance (E_kin + E_pot + E_diss - E_0) / E_0 = {self.energy_error:.3g}",
        ]


def run(engine, scene: Scene, writer: H5MDWriter, progress: bool = True) -> Summary:
    """Advance `engine` to the scene's end, writing every sample and snapshot."""
    times = [t for t in scene.sample_times() if t >= engine.time - 1e-12]
    snapshots = set(scene.snapshot_times())
    n = scene.n_particles
    bar = _progress_bar(scene.t_end, engine.time, progress)
    start = wallclock.perf_counter()
    e0 = t0_temperature = None
    obs = {}
    try:
        for t in times:
            engine.advance_to(t)
            obs = dict(engine.observables())
            total = obs["kinetic_energy"] + obs["potential_energy"] + obs["dissipated_energy"]
            if e0 is None:
                e0, t0_temperature = total, scene["system"]["temperature"]
            obs["temperature"] = 2.0 * obs["kinetic_energy"] / (3.0 * n)
            obs["energy_error"] = (total - e0) / e0 if e0 else 0.0
            writer.write_sample(engine.step, engine.time, obs)
            if t in snapshots:
                writer.write_snapshot(engine.state())
            bad = [k for k, v in obs.items() if not math.isfinite(v)]
            if bad:
                raise SimulationError(f"non-finite {', '.join(bad)} at t = {engine.time:.6g}: lower md.dt")
            if abs(obs["energy_error"]) > engine.energy_tolerance:
                raise SimulationError(
                    f"energy balance broken at t = {engine.time:.6g}: relative error {obs['energy_error']:.3g} "
                    f"exceeds the tolerance {engine.energy_tolerance:.3g}; lower md.dt or raise md.stiffness"
                )
            bar.update(min(engine.time, bar.total) - bar.n)
            bar.set_postfix_str(f"T/T0={obs['temperature'] / t0_temperature:.4f}", refresh=False)
    except SimulationError as err:
        writer.set_metadata(status=f"failed: {err}", wall_time=wallclock.perf_counter() - start)
        raise
    finally:
        bar.close()
    writer.set_metadata(status="complete", wall_time=wallclock.perf_counter() - start, **engine.metadata())
    return Summary(
        engine=engine.name, time=engine.time, temperature_ratio=obs["temperature"] / scene["system"]["temperature"],
        ruptures=int(obs["rupture_count"]), bridges=int(obs["bridge_count"]), energy_error=obs["energy_error"],
        wall_time=wallclock.perf_counter() - start, steps=engine.step,
    )


def _progress_bar(total: float, initial: float, enabled: bool):
    from tqdm import tqdm

    return tqdm(
        total=total, initial=initial, disable=not enabled, unit="time", unit_scale=False, dynamic_ncols=True,
        bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}, {rate_fmt}{postfix}]",
    )
