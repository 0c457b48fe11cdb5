"""MD against the event-driven reference from the same initial states, thin and thick film.

Exits 1 unless `wetmd compare` says "agree" for every film (t0 and T within tolerance + noise).

    python validation/md_vs_ed/run.py [--n 1000] [--t-end 1.0] [--seeds 2] [--runs DIR] [--films thin,thick]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from wetmd import __version__
from wetmd.compare import compare
from wetmd.provenance import source_commit
from wetmd.scene import Scene


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--runs", default="/tmp/wetmd-validation/compare")
    parser.add_argument("--films", default="thin,thick")
    args = parser.parse_args(argv)
    failed = []
    for film in args.films.split(","):
        scene = Scene.from_dict({"system": {"n_particles": args.n}, "capillary": {"film": film},
                                 "run": {"t_end": args.t_end, "sample_interval": 0.01, "snapshots": 5}})
        runs = Path(args.runs) / film
        result = compare(scene, args.seeds, runs)
        print(f"{film} film: {result['verdict'] or 'no verdict'} ({result['verdict_reason']})")
        if result["verdict"] != "agree":
            failed.append(film)
        target = Path(__file__).parent / f"report-{film}"
        target.mkdir(exist_ok=True)
        for name in ("report.md", "comparison.json", "cooling.png", "deviation.png", "counts.png", "clusters.png"):
            shutil.copy(runs / name, target / name)
        provenance = {"commit": source_commit(Path(__file__).parent), "version": __version__,
                      "seeds": args.seeds, "scene": scene.to_dict()}
        (target / "provenance.json").write_text(json.dumps(provenance, indent=1) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
