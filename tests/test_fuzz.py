"""Fuzzing the inputs: any scene text or H5MD file is accepted or rejected with a ValueError."""

import tempfile
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wetmd.io.h5md import RunFile, read_initial_state
from wetmd.scene import SCHEMA, Scene

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12), st.lists(st.integers(), max_size=3),
)
keys = st.sampled_from([k for keys in SCHEMA.values() for k in keys] + ["bogus"])
sections = st.sampled_from(list(SCHEMA) + ["bogus"])
tables = st.dictionaries(sections, st.one_of(scalars, st.dictionaries(keys, scalars, max_size=4)), max_size=4)


def accepted_or_value_error(call):
    try:
        call()
    except ValueError:
        pass


@SETTINGS
@given(tables)
def test_scene_from_any_table(data):
    data = {s: ({k: v for k, v in keys.items() if v is not None} if isinstance(keys, dict) else keys)
            for s, keys in data.items() if keys is not None}
    accepted_or_value_error(lambda: Scene.from_dict(data))


@SETTINGS
@given(st.text(max_size=300))
def test_scene_from_any_text(text):
    accepted_or_value_error(lambda: Scene.from_toml(text))


@SETTINGS
@given(st.lists(st.text(max_size=30), max_size=4))
def test_overrides_from_any_text(items):
    accepted_or_value_error(lambda: Scene.default().with_overrides(items))


arrays = st.one_of(
    st.builds(lambda n, fill: np.full((n, 3), fill), st.integers(0, 60), st.floats(-1e3, 1e3)),
    st.builds(lambda n: np.random.default_rng(n).uniform(0, 17.0, size=(n, 3)), st.integers(0, 60)),
    st.builds(lambda n: np.arange(n, dtype=np.int32), st.integers(0, 10)),
    st.just(np.array([b"text", b"more"])),
    st.just(np.array(np.nan)),
    st.builds(lambda n: np.zeros((2, n, 3)), st.integers(0, 40)),
)
ELEMENTS = ["particles/all/position", "particles/all/velocity", "particles/all/box/edges", "particles/all/image",
            "particles/all/position/value", "particles/all/velocity/value", "particles/all/position/time",
            "particles/all/position/step", "connectivity/bridges/value", "observables/rupture_count/step",
            "parameters/wetmd"]


@pytest.mark.slow
@SETTINGS
@given(st.dictionaries(st.sampled_from(ELEMENTS), arrays, max_size=6), st.booleans())
def test_h5md_reader_on_any_structure(content, as_walls):
    scene = Scene.from_dict({"system": {"n_particles": 40, "volume_fraction": 0.05}})
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.h5"
        with h5py.File(path, "w") as f:
            for name, value in sorted(content.items()):
                try:
                    f[name] = value
                except (ValueError, TypeError, KeyError, OSError):
                    pass  # a path blocked by an earlier dataset: skip
            if "particles/all/box" in f and isinstance(f["particles/all/box"], h5py.Group):
                f["particles/all/box"].attrs["boundary"] = ["periodic", "periodic", "none" if as_walls else "periodic"]
        accepted_or_value_error(lambda: read_initial_state(path, scene))

        def read_all():
            with RunFile(path) as run:
                run.scene, run.metadata, run.observable_names(), run.snapshot_count, run.snapshot_times()
                run.snapshot(-1)

        accepted_or_value_error(read_all)


@SETTINGS
@given(st.binary(max_size=2000))
def test_h5md_reader_on_any_bytes(blob):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bytes.h5"
        path.write_bytes(blob)
        accepted_or_value_error(lambda: RunFile(path))


def test_truncated_run_file_is_rejected(tmp_path):
    from wetmd.cli import main

    out = tmp_path / "run.h5"
    assert main(["run", "--engine", "ed", "--out", str(out), "--quiet", "--set", "system.n_particles=100",
                 "--set", "run.t_end=0.01", "--set", "run.sample_interval=0.005"]) == 0
    data = out.read_bytes()
    (tmp_path / "cut.h5").write_bytes(data[: len(data) // 3])
    accepted_or_value_error(lambda: RunFile(tmp_path / "cut.h5").snapshot(-1))
    assert main(["analyze", str(tmp_path / "cut.h5")]) == 2


def test_debug_shows_the_traceback(capsys):
    import pytest

    from wetmd.cli import main

    with pytest.raises(ValueError, match="system.n_particles = 1"):
        main(["--debug", "run", "--set", "system.n_particles=1"])


def test_debug_after_the_command_too():
    import pytest

    from wetmd.cli import main

    with pytest.raises(ValueError, match="system.n_particles = 1"):
        main(["run", "--debug", "--set", "system.n_particles=1"])
