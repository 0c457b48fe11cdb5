"""Where a result came from: the commit of the checkout a report was made in."""

from __future__ import annotations

import subprocess
from pathlib import Path


def source_commit(folder: str | Path) -> str:
    """The short hash of HEAD of the git checkout holding `folder` ('' outside one), the
    commit every validation report records beside the version and the scene."""
    return subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True).stdout.strip()


def write_report(folder: str | Path, stem: str, report: dict, lines: list[str]) -> None:
    """A validation script's outputs: `report` as ``stem.json`` and the table `lines` as
    ``stem.md`` in `folder`, the table also printed."""
    import json

    folder = Path(folder)
    (folder / f"{stem}.json").write_text(json.dumps(report, indent=1) + "\n")
    (folder / f"{stem}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
