"""Every command of the README runs as written, in order, so that the README cannot drift
from the code. Only the size changes (`SMALL`): the README's N and the benchmark's sizes
would take minutes to hours; every other key and flag is the README's own."""

import os
import re
import shlex
from pathlib import Path

import pytest

from wetmd.cli import main

ROOT = Path(__file__).resolve().parent.parent

SMALL = {"system.n_particles": 128, "system.volume_fraction": 0.1}
"""The size every scene-reading command gets (appended last, so it wins): 128 particles,
and a denser gas so that t0 (inversely proportional to the density) takes fewer steps."""
SPARSE = {"run.sample_interval": 0.05, "run.snapshots": 3}
"""Sampling added where the command and its scene file leave it open (fewer samples and
snapshots to write); what the README sets is kept."""
BENCH = ["--steps", "10", "--repeats", "1", "--clustered-reference", "64"]
"""The benchmark's block size and clustered reference, beside its sizes replaced by 256."""
SCENE_COMMANDS = ("run", "scene", "compare", "scan")
"""The commands that take ``--set`` (a ``run --resume`` takes none: its scene is the checkpoint's)."""


def readme_blocks() -> list[list[str]]:
    """The README's ```bash blocks, each as its list of commands (continuation lines joined)."""
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, re.S)
    return [[line.strip() for line in block.replace("\\\n", " ").splitlines() if line.strip()] for block in blocks]


def readme_commands() -> list[str]:
    return [line for block in readme_blocks() for line in block if line.startswith(("wetmd", "pytest"))]


def small(argv: list[str], scene_file_keys: set[str]) -> list[str]:
    """`argv` (after ``wetmd``) at the test's size: `SMALL` appended, `SPARSE` where neither
    `argv` nor the scene file sets it; the benchmark's sizes replaced."""
    command = argv[0]
    if command == "bench":
        argv = [("256" if k and argv[k - 1] == "--sizes" else item) for k, item in enumerate(argv)]
        return argv + BENCH
    if command not in SCENE_COMMANDS or "--resume" in argv:
        return argv
    given = {item.partition("=")[0] for k, item in enumerate(argv) if k and argv[k - 1] == "--set"} | scene_file_keys
    extra = {**{k: v for k, v in SPARSE.items() if k not in given}, **SMALL}
    return argv + [item for key, value in extra.items() for item in ("--set", f"{key}={value}")]


def scene_file_keys(argv: list[str]) -> set[str]:
    """The ``section.key`` names set by the scene file that `argv` names, if any."""
    import tomllib

    files = [item for item in argv[1:2] if item.endswith(".toml") and Path(item).exists()]
    if not files:
        return set()
    data = tomllib.loads(Path(files[0]).read_text())
    return {f"{section}.{key}" for section, table in data.items() for key in table}


def test_the_setup_is_what_ci_runs_and_the_test_command_is_pytest():
    """The README's set-up block is `.ci/run`'s install, line for line, and both run `pytest`."""
    setup = readme_blocks()[0]
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert setup == [line for line in ci if line in setup] and len(setup) == 4
    assert "pytest" in readme_commands() and ci[-1] == "pytest"


@pytest.mark.slow
def test_every_readme_command_runs_as_written_in_order(tmp_path, monkeypatch, capsys, clustered_cache):
    """Each `wetmd` command of the README, in order, in one folder (`examples/` beside it, as
    in a clone): exit 0 (`compare` 0 or 1: its verdict at 128 particles is not the point
    here, and 1 is its "differ"), and what it says it writes is there."""
    monkeypatch.chdir(tmp_path)
    os.symlink(ROOT / "examples", tmp_path / "examples")
    commands = [line for line in readme_commands() if line.startswith("wetmd")]
    assert commands[0] == "wetmd run" and len(commands) == 14
    for line in commands:
        argv = shlex.split(line, comments=True)[1:]
        target = None
        if ">" in argv:  # `wetmd scene > my.toml`
            argv, target = argv[: argv.index(">")], argv[argv.index(">") + 1]
        argv = small(argv, scene_file_keys(argv))
        capsys.readouterr()
        status = main(argv)
        out = capsys.readouterr().out
        assert status in ((0, 1) if argv[0] == "compare" else (0,)), f"{line}: exit {status}"
        if target:
            Path(target).write_text(out)
    for made in ("my.toml", "ed.h5md", "md.h5md", "late.h5md", "analysis/summary.md", "compare/report.md",
                 "scan/scan.md", "bench/bench.md", "ed.xyz"):
        assert (tmp_path / made).exists(), made
    assert len(list((tmp_path / "runs").glob("*.h5md"))) == 2  # `wetmd run` and the thick-film run
