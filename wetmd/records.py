"""Flat records of frozen parameter sets and engine clocks: a dataclass as the scalars a
file holds (HDF5 attributes, checkpoint entries) and back, each field cast to its declared
type (h5py returns numpy scalars)."""

from __future__ import annotations

import math
from dataclasses import asdict, fields
from typing import ClassVar

_CASTS = {"bool": bool, "int": int, "float": float, "str": str}


def json_value(value):
    """A numpy scalar or array as its Python number or list (json.dumps' `default`)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def finite_or_none(value):
    """A number for a JSON record: None where it is None, NaN or infinite."""
    return None if value is None or (isinstance(value, float) and not math.isfinite(value)) else value


def to_flat(record, prefix: str = "") -> dict:
    """Every field of the dataclass instance `record` as ``prefix + name``."""
    return {f"{prefix}{key}": value for key, value in asdict(record).items()}


def from_flat(cls, values: dict, prefix: str = "", defaults: dict | None = None):
    """An instance of the dataclass `cls` from ``values[prefix + name]`` for each field
    (``defaults[name]`` where `values` lacks it), cast to the field's declared type.

    Raises:
        KeyError: a field is in neither `values` nor `defaults`.
    """
    defaults = defaults or {}
    out = {}
    for f in fields(cls):
        key = prefix + f.name
        value = values[key] if key in values or f.name not in defaults else defaults[f.name]
        out[f.name] = _CASTS[f.type](value)
    return cls(**out)


class FileRecord:
    """A frozen dataclass a run file records as attributes ``PREFIX + name`` (an engine's
    model): `metadata` writes it, `from_metadata` reads it back."""

    PREFIX: ClassVar[str]

    def metadata(self) -> dict:
        """Every field as ``PREFIX + name`` (attributes of the run file's /parameters/wetmd)."""
        return to_flat(self, self.PREFIX)

    @classmethod
    def from_metadata(cls, attributes: dict):
        """The record a run file holds, or None if it lacks a field (older versions)."""
        try:
            return from_flat(cls, attributes, cls.PREFIX)
        except KeyError:
            return None
