"""Scene -> run -> analysis from Python (docs/api.md walks through it).

A thick-film gas run to t0 with the event-driven engine, then the MD from the
event-driven state at t0/2 for the second half, and both analysed. At the handoff the
velocities are scaled once (`soft_sphere_state`) so that the MD's potential energy (its
soft cores; with the shell law also its rupture shells) does not come out of the kinetic
energy: without it the MD's T falls below the event-driven T from the first steps on (a
few per cent in a clustered gas with the shell law), which the cooling figure would show
as a difference between the engines:

    python examples/scene_to_analysis.py [--particles 500] [--out example]
"""

import argparse
from pathlib import Path

from wetmd.analysis.run import analyze_run, write_report
from wetmd.handoff import soft_sphere_state
from wetmd.io.h5md import RunFile
from wetmd.runner import run_to_file
from wetmd.scene import Scene


def main(particles: int = 500, out: str = "example", t_end: float = 1.0) -> dict:
    scene = Scene.from_dict({
        "system": {"n_particles": particles, "boundaries": "periodic", "seed": 7},
        "capillary": {"film": "thick"},
        "run": {"t_end": t_end, "sample_interval": t_end / 50, "snapshots": 3},
    })
    print(f"t0 = {scene.t0:.1f} tau, box edge {scene.box_length:.2f} d")

    folder = Path(out)
    summary = run_to_file(scene, "ed", folder / "ed.h5md", overwrite=True)
    print("\n".join(summary.lines()))

    with RunFile(folder / "ed.h5md") as run:
        middle = run.snapshot(1)  # the snapshot at t_end / 2
    print(f"T/T0 at t = {middle.time:.4g}: {middle.temperature() / 45:.3f}, {len(middle.bridges)} bridges")

    # the MD from that state for the second half (t_unit = "time": t_end in tau), at the
    # event-driven temperature once its soft cores have taken their potential energy
    later = scene.replace(run={"t_end": 2 * middle.time, "t_unit": "time", "sample_interval": middle.time / 25})
    handoff, factor = soft_sphere_state(middle, later)
    print(f"velocities scaled by {factor:.5f} at the handoff for the MD's potential energy")
    run_to_file(later, "md", folder / "md.h5md", state=handoff, overwrite=True)

    result = analyze_run(folder / "ed.h5md")  # a RunSummary: its fits and series as attributes
    print(f"t0 fitted {result.cooling.t0:.1f} against {result.t0_theory:.1f} from theory; "
          f"mean cluster mass per snapshot {result.series.cluster_mass_mean}")
    write_report([folder / "ed.h5md", folder / "md.h5md"], folder / "analysis")  # figures + summary.md
    return {"summary": result, "handoff_factor": factor, "handoff_kinetic_energy": middle.kinetic_energy()}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--particles", type=int, default=500, help="particle count (default 500)")
    parser.add_argument("--out", default="example", help="output folder (default example)")
    args = parser.parse_args()
    main(args.particles, args.out)
