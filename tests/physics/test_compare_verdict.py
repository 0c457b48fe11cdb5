"""`wetmd compare`'s paired verdict at the command's own defaults (N = 1000, to t0, three
seeds): "agree" for the default MD, "differ" for an MD known to run a few per cent off."""

import shutil

import h5py
import pytest

from wetmd.compare import compare, judge
from wetmd.scene import Scene

OFFSET = 1.04
"""The known error: the MD's temperature scaled by 4 %, a little beyond the 3 % tolerance."""


@pytest.mark.slow
def test_the_paired_verdict_agrees_for_the_default_and_differs_for_an_md_four_per_cent_warm(tmp_path):
    scene = Scene.default()
    result = compare(scene, 3, tmp_path / "cmp")
    assert result["verdict"] == "agree", result["verdict_reason"]
    mean = next(c for c in result["checks"] if c["name"] == "T, mean over the window")
    low, high = mean["interval"]
    assert high - low < 0.015  # the pairs' noise: narrow enough to tell 4 % from 3 %

    warm = []  # the same MD runs, their temperature 4 % high: an MD known to be off
    for path in result["runs"]["md"]:
        copy = tmp_path / f"warm-{path.rsplit('/', 1)[-1]}"
        shutil.copy(path, copy)
        with h5py.File(copy, "r+") as f:
            f["observables/temperature/value"][...] *= OFFSET
        warm.append(str(copy))
    off, _ = judge(scene, {"ed": result["runs"]["ed"], "md": warm}, tmp_path)
    assert off["verdict"] == "differ", off["verdict_reason"]
    assert "T, mean over the window" in [c["name"] for c in off["checks"] if c["ok"] is False]
