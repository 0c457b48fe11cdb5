"""MD against the event-driven reference from the same initial states, thin and thick film.

    python validation/md_vs_ed/run.py [--n 1000] [--t-end 1.0] [--seeds 3] [--films thin,thick]

`wetmd compare` per film, its runs in the run cache (`wetmd.study.runs_folder`, study
"md_vs_ed/FILM"), reused when complete; its report, figures and provenance.json copied to
report-FILM/. Exits 1 unless it says "agree" for every film (its paired Student-t
intervals of T's window mean, T's largest excursion and t0 reach within their tolerances).
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from wetmd import study
from wetmd.compare import compare

OUTPUTS = ("report.md", "comparison.json", "cooling.png", "deviation.png", "counts.png", "clusters.png")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--films", default="thin,thick")
    args = parser.parse_args(argv)
    failed = []
    for film in args.films.split(","):
        scene = study.scene(system={"n_particles": args.n}, capillary={"film": film},
                            run={"t_end": args.t_end, "sample_interval": 0.01, "snapshots": 5})
        runs = study.runs_folder(f"md_vs_ed/{film}")
        result = compare(scene, args.seeds, runs)
        print(f"{film} film: {result['verdict'] or 'no verdict'} ({result['verdict_reason']})")
        if result["verdict"] != "agree":
            failed.append(f"{film} film")
        target = Path(__file__).parent / f"report-{film}"
        target.mkdir(exist_ok=True)
        for name in OUTPUTS:
            shutil.copy(runs / name, target / name)
        (target / "provenance.json").write_text(json.dumps(
            {**study.provenance(__file__, argv), "seeds": args.seeds, "scene": scene.to_dict()}, indent=1) + "\n")
    line, status = study.verdict(failed)
    print(line)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
