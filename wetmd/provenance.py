"""Where a result came from: the commit of the checkout a report was made in."""

from __future__ import annotations

import subprocess
from pathlib import Path


def source_commit(folder: str | Path) -> str:
    """The short hash of HEAD of the git checkout holding `folder` ('' outside one), the
    commit every validation report records beside the version and the scene."""
    return subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True).stdout.strip()
