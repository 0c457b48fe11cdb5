"""Checkpoints: the complete state of a run, written atomically beside its output.

A checkpoint of ``run.h5`` is ``run.h5.checkpoint``: an HDF5 file with the engine's
arrays as datasets and its scalars as attributes, plus the scene (TOML) and the
driver's position in the sample schedule. It is written to a temporary file and
moved into place with `os.replace`, so the previous checkpoint survives a crash or
a full disk mid-write.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from ..scene import Scene


def checkpoint_path(output: str | Path) -> Path:
    """Where the checkpoint of the output file `output` lives."""
    return Path(str(output) + ".checkpoint")


def write_checkpoint(path: str | Path, scene: Scene, engine: str, saved: dict, driver: dict) -> None:
    """Write `saved` (engine arrays and scalars) and `driver` (scalars) atomically to `path`."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["scene"] = scene.to_toml()
            f.attrs["engine"] = engine
            group = f.create_group("engine")
            for key, value in saved.items():
                if isinstance(value, np.ndarray):
                    group.create_dataset(key, data=value)
                else:
                    group.attrs[key] = value
            for key, value in driver.items():
                f.attrs[f"driver_{key}"] = value
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def read_checkpoint(path: str | Path, arrays: bool = True) -> tuple[Scene, str, dict, dict]:
    """(scene, engine name, engine state, driver state) of a checkpoint file; with
    `arrays` false the engine's datasets are not read (only its scalars)."""
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            scene = Scene.from_toml(_text(f.attrs["scene"]))
            engine = _text(f.attrs["engine"])
            group = f["engine"]
            saved = {key: group[key][()] for key in group} if arrays else {}
            saved.update({key: value for key, value in group.attrs.items()})
            driver = {key[len("driver_"):]: value for key, value in f.attrs.items() if key.startswith("driver_")}
    except FileNotFoundError:
        raise ValueError(f"no checkpoint {str(path)!r} to resume from") from None
    except (OSError, KeyError) as err:
        raise ValueError(f"checkpoint {str(path)!r} is unreadable or incomplete ({err})") from None
    return scene, engine, saved, driver


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)
