"""Every file under examples/ runs: the scenes (shortened) and the Python example (small)."""

import runpy
import sys
from pathlib import Path

import pytest
from helpers import assignments, small_run

from wetmd.cli import main
from wetmd.io.h5md import RunFile
from wetmd.scene import Scene

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SHORT = small_run(200, 0.02, quiet=True, sample_interval=0.01)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.name)
def test_example_scene_runs(path, tmp_path):
    Scene.load(path)  # as written: valid
    out = tmp_path / "run.h5md"
    assert main(["run", str(path), "--engine", "ed", "--out", str(out), *SHORT]) == 0
    with RunFile(out) as run:
        assert run.metadata["status"] == "complete" and run.scene == Scene.load(path).with_overrides(
            assignments(SHORT))


@pytest.mark.slow
def test_python_example_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["scene_to_analysis.py"])
    module = runpy.run_path(str(EXAMPLES / "scene_to_analysis.py"))  # not as __main__: defines main only
    result = module["main"](particles=150, out=str(tmp_path / "example"), t_end=0.05)
    assert result["summary"].n_particles == 150
    assert (tmp_path / "example" / "analysis" / "summary.md").exists()
    with RunFile(tmp_path / "example" / "md.h5md") as run:
        assert run.metadata["status"] == "complete"
        _, kinetic = run.observable("kinetic_energy")
    # the handoff matched the temperature: the MD starts with the event-driven kinetic energy
    # scaled by factor^2 > 1, the share its soft cores then take as potential energy
    assert result["handoff_factor"] > 1.0
    assert kinetic[0] == pytest.approx(result["handoff_factor"] ** 2 * result["handoff_kinetic_energy"], rel=1e-12)
