"""H5MD output (h5py): one file per run, readable after every flush.

Layout (H5MD 1.1; written out in full in docs/output.md):

* ``/h5md``: version, author, creator (wetmd and its version); ``modules/units``
  declares the reduced unit system (`UNIT_SYMBOLS`)
* ``/particles/all/box``: dimension 3, boundary per axis, ``edges/{step,time,value}``
  [d], one row per snapshot (the time-dependent form MDAnalysis' reader takes)
* ``/particles/all/{position,image,velocity}/{step,time,value}``: snapshots, one
  HDF5 chunk per frame
* ``/connectivity/bridges/{step,time,value}``: bridged pairs per snapshot,
  shape (snapshots, capacity, 2), padded with -1 (attribute ``fill_value``)
* ``/observables/<name>/{step,time,value}``: one row per sample
* ``/parameters/wetmd``: the scene as TOML text (attribute ``scene``), the engine,
  versions, device and wall time as attributes

Units: every dimensionful ``value`` and ``time`` dataset carries a ``unit``
attribute in the H5MD unit-string grammar, except those MDAnalysis checks
(``position``, ``velocity`` and their ``time``): its reader refuses any unit
outside its table of physical units, and reduced units have no entry there.
Those elements are in the same reduced units (d, d/tau, tau), as docs/output.md says.
"""

from __future__ import annotations

import functools
import platform
from pathlib import Path

import h5py
import numpy as np

from ..box import Box
from ..scene import Scene
from ..state import State, normalise_pairs
from ..units import DIAMETER

H5MD_VERSION = (1, 1)
PAIR_FILL = -1
EXTENSION = ".h5md"
"""The default extension of run files; any other (``.h5``) is read the same way."""

UNIT_SYSTEM = "reduced"
UNIT_SYMBOLS = {
    "d": "length: the particle diameter",
    "tau": "time: d (m / dE)^(1/2)",
    "dE": "energy: the bridge rupture energy (also granular temperature)",
}
"""The reduced unit system, declared in /h5md/modules/units (particle mass m = 1)."""

LENGTH, TIME, ENERGY = "d", "tau", "dE"
OBSERVABLE_UNITS = {
    "temperature": ENERGY, "kinetic_energy": ENERGY, "potential_energy": ENERGY, "dissipated_energy": ENERGY,
    "max_overlap": LENGTH, "events_per_second": "s-1", "stiffness": "dE d-2", "time_step": TIME,
}
"""Units of the observables; the others (counts, the relative energy error) are pure numbers."""

WITHOUT_UNITS = ("position", "velocity")
"""Particle elements written without ``unit`` attributes, so that MDAnalysis opens them."""


def _version() -> str:
    from .. import __version__

    return __version__


class _OpenFile:
    """An open h5py file in ``self.file``, closed by `close` or a ``with`` block."""

    file: h5py.File

    def close(self) -> None:
        if self.file.id.valid:
            self.file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


GROWING_CHUNK = 1024
"""Chunk length along an axis that grows (the bridge list of a snapshot)."""


def _set_unit(dataset: h5py.Dataset, unit: str) -> None:
    dataset.attrs["unit"] = np.bytes_(unit)  # H5MD: fixed-length ASCII string


class WriterLock:
    """The one writer of a run file: an exclusive advisory lock (flock) on ``RUN.lock``
    beside it, taken before the file is created or reopened and given up (the lock file
    removed) when the writer closes. A second writer of the same file, such as a resumed
    run while the first still goes on, raises `RunFileBusy` where the two would have
    written over each other; readers take no lock. The kernel drops the lock of a killed
    process, so a stale lock file never blocks a later run."""

    def __init__(self, path: Path):
        import fcntl

        from ..errors import RunFileBusy

        self.path = path.with_name(path.name + ".lock")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.handle = open(self.path, "w")
        try:
            fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.handle.close()
            raise RunFileBusy(f"run file {str(path)!r} is being written by another process (it holds "
                              f"{self.path.name}); wait for it to end or stop it") from None

    def release(self) -> None:
        if not self.handle.closed:
            self.path.unlink(missing_ok=True)  # while still held: a newcomer makes and locks a new file
            self.handle.close()


class H5MDWriter(_OpenFile):
    """Writes one run: observables at every sample, snapshots at the requested times.

    Every write is followed by a flush, so a run killed midway leaves a file that
    h5py opens and `RunFile` reads up to the last complete sample. One writer at a time
    (`WriterLock`).
    """

    def __init__(self, path: str | Path, scene: Scene, engine: str, metadata: dict | None = None,
                 overwrite: bool = False):
        self.path = Path(path)
        if self.path.exists() and not overwrite:
            raise FileExistsError(f"output {str(self.path)!r} exists; pass --force to overwrite it")
        self.lock = WriterLock(self.path)  # before "w" truncates a file that another writer may hold
        try:
            self._create(scene, engine, metadata)
        except BaseException:
            self.close()
            raise

    def _create(self, scene: Scene, engine: str, metadata: dict | None) -> None:
        # default (earliest) file format: no consistency flags, so a killed writer leaves a file others can open;
        # no HDF5 lock, so that h5py (another process, or this one) can read the run while it is written
        self.file = h5py.File(self.path, "w", locking=False)
        box = Box.of(scene)
        n = scene.n_particles
        meta = self.file.create_group("h5md")
        meta.attrs["version"] = np.array(H5MD_VERSION, dtype=np.int32)
        meta.create_group("author").attrs["name"] = "wetmd user"
        creator = meta.create_group("creator")
        creator.attrs["name"] = "wetmd"
        creator.attrs["version"] = _version()
        units = meta.create_group("modules/units")
        units.attrs["version"] = np.array((1, 0), dtype=np.int32)
        units.attrs["system"] = np.bytes_(UNIT_SYSTEM)
        for symbol, meaning in UNIT_SYMBOLS.items():
            units.attrs[symbol] = np.bytes_(meaning)
        particles = self.file.create_group("particles/all")
        box_group = particles.create_group("box")
        box_group.attrs["dimension"] = 3
        box_group.attrs["boundary"] = np.array(box.boundary, dtype="S8")
        diameter = particles.create_dataset("diameter", data=np.full(n, DIAMETER))
        _set_unit(diameter, LENGTH)
        self.edges = np.full(3, box.length)
        params = self.file.create_group("parameters/wetmd")
        self.record_scene(scene)
        params.attrs["engine"] = engine
        params.attrs["python"] = platform.python_version()
        params.attrs["numpy"] = np.__version__
        params.attrs["h5py"] = h5py.__version__
        for key, value in (metadata or {}).items():
            params.attrs[key] = value
        params.attrs["status"] = "running"  # then "complete", "interrupted at t = ...", "failed: ..."
        self.n_particles = n
        self.file.flush()

    def close(self) -> None:
        if getattr(self, "file", None) is not None:
            super().close()
        self.lock.release()

    @classmethod
    def reopen(cls, path: str | Path, last_step: int) -> "H5MDWriter":
        """Open an existing run file to append to, dropping every row after `last_step`
        (rows a killed run wrote past its last checkpoint)."""
        writer = cls.__new__(cls)
        writer.path = Path(path)
        writer.lock = WriterLock(writer.path)
        try:
            writer._append_from(last_step)
        except BaseException:
            writer.close()
            raise
        return writer

    def _append_from(self, last_step: int) -> None:
        """Open the file to append and cut every row after `last_step` (`reopen`)."""
        try:
            self.file = h5py.File(self.path, "r+", locking=False)
        except OSError as err:
            raise ValueError(f"cannot reopen {str(self.path)!r} to resume ({err})") from None
        try:
            self.n_particles = len(self.file["particles/all/diameter"])
            scene = Scene.from_toml(_text(self.file["parameters/wetmd"].attrs["scene"]))
        except KeyError as err:
            raise ValueError(f"cannot reopen {str(self.path)!r} to resume: not a wetmd run file ({err})") from None
        self.edges = np.full(3, Box.of(scene).length)
        groups = []
        self.file.visititems(lambda name, obj: groups.append(obj) if isinstance(obj, h5py.Group) and "step" in obj else None)
        for group in groups:
            keep = int(np.searchsorted(group["step"][:], last_step, side="right"))
            for name in ("step", "time", "value"):
                group[name].resize(keep, axis=0)
        self.file["parameters/wetmd"].attrs["status"] = "running"
        self.file.flush()

    def record_scene(self, scene: Scene) -> None:
        """The scene in /parameters/wetmd: as TOML (``scene``) and key by key."""
        params = self.file["parameters/wetmd"]
        params.attrs["scene"] = scene.to_toml()
        for section, keys in scene.to_dict().items():
            for key, value in keys.items():
                params.attrs[f"{section}.{key}"] = value

    # ------------------------------------------------------------- elements
    def _element(self, parent: str, name: str, shape: tuple, dtype, fill=None, unit: str | None = None) -> h5py.Group:
        """The time-dependent element `parent`/`name` with rows of `shape` (0: grows as needed).

        Scalar series are chunked by 256 rows; arrays by one row (a frame), an axis
        that grows (size 0) by `GROWING_CHUNK` entries.
        """
        path = f"{parent}/{name}"
        if path in self.file:
            return self.file[path]
        group = self.file.create_group(path)
        group.create_dataset("step", shape=(0,), maxshape=(None,), dtype=np.int64, chunks=(256,))
        time = group.create_dataset("time", shape=(0,), maxshape=(None,), dtype=np.float64, chunks=(256,))
        chunks = (1, *[s or GROWING_CHUNK for s in shape]) if shape else (256,)
        value = group.create_dataset(
            "value", shape=(0, *shape), maxshape=(None, *[None] * len(shape)), dtype=dtype,
            chunks=chunks, fillvalue=fill,
        )
        if fill is not None:
            value.attrs["fill_value"] = fill
        if name not in WITHOUT_UNITS:
            _set_unit(time, TIME)
            if unit:
                _set_unit(value, unit)
        return group

    @staticmethod
    def _append(group: h5py.Group, step: int, time: float, value) -> None:
        k = group["step"].shape[0]
        for name, item in (("step", step), ("time", time)):
            group[name].resize((k + 1,))
            group[name][k] = item
        value = np.asarray(value)
        data = group["value"]
        new_shape = (k + 1, *np.maximum(data.shape[1:], value.shape)) if value.ndim else (k + 1,)
        data.resize(new_shape)
        if value.ndim:
            data[(k, *[slice(0, s) for s in value.shape])] = value
        else:
            data[k] = value

    def write_sample(self, step: int, time: float, observables: dict[str, float]) -> None:
        """Append one row of scalar observables (name -> value) at `time` [time]."""
        for name, value in observables.items():
            dtype = np.int64 if isinstance(value, (int, np.integer)) else np.float64
            element = self._element("observables", name, (), dtype, unit=OBSERVABLE_UNITS.get(name))
            self._append(element, step, time, value)
        self.file.flush()

    def write_snapshot(self, state: State) -> None:
        """Append positions, images, velocities and the bridged pairs of `state`."""
        n = self.n_particles
        for name, value, dtype in (
            ("position", state.positions, np.float64),
            ("image", state.images, np.int64),
            ("velocity", state.velocities, np.float64),
        ):
            self._append(self._element("particles/all", name, (n, 3), dtype), state.step, state.time, value)
        edges = self._element("particles/all/box", "edges", (3,), np.float64, unit=LENGTH)
        self._append(edges, state.step, state.time, self.edges)
        bridges = self._element("connectivity", "bridges", (0, 2), np.int64, fill=PAIR_FILL)
        bridges.attrs["particles_group"] = self.file["particles/all"].ref
        self._append(bridges, state.step, state.time, state.bridges)
        self.file.flush()

    def set_metadata(self, **items) -> None:
        """Attributes of /parameters/wetmd (wall time, device, ...)."""
        for key, value in items.items():
            self.file["parameters/wetmd"].attrs[key] = value
        self.file.flush()


def _reading(method):
    """Turn whatever a malformed file makes h5py or numpy raise into a ValueError naming the file."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except ValueError:
            raise
        except (KeyError, TypeError, IndexError, AttributeError, OSError, RuntimeError) as err:
            raise ValueError(f"{str(self.path)!r}: malformed H5MD content ({type(err).__name__}: {err})") from None

    return wrapper


class RunFile(_OpenFile):
    """Reads an H5MD file: wetmd's own runs, or any file in the H5MD particle layout.

    Raises `ValueError` with the reason when the file is not HDF5 or lacks what is asked.
    """

    @_reading
    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.file = _open_for_reading(self.path)
        except FileNotFoundError:
            raise ValueError(f"{str(self.path)!r}: no such file") from None
        except OSError as err:
            raise ValueError(f"{str(self.path)!r} is not a readable HDF5 file ({err})") from None
        if "particles" not in self.file or not len(self.file["particles"]):
            self.close()
            raise ValueError(f"{str(self.path)!r} is not an H5MD file: it has no /particles group")
        group = "all" if "all" in self.file["particles"] else sorted(self.file["particles"])[0]
        self.particles = self.file["particles"][group]

    # ------------------------------------------------------------- metadata
    @property
    @_reading
    def scene(self) -> Scene | None:
        """The scene a wetmd run was made with (None for other writers' files)."""
        attrs = self.file.get("parameters/wetmd")
        if attrs is None or "scene" not in attrs.attrs:
            return None
        return Scene.from_toml(_text(attrs.attrs["scene"]))

    @property
    @_reading
    def metadata(self) -> dict:
        group = self.file.get("parameters/wetmd")
        return {k: _text(v) for k, v in group.attrs.items()} if group is not None else {}

    @_reading
    def box(self) -> Box:
        """The box from /particles/<group>/box: cubic, periodic in x and y."""
        try:
            box = self.particles["box"]
            edges = box["edges"]
        except KeyError:
            raise ValueError(f"{str(self.path)!r}: no box/edges in {self.particles.name}") from None
        if isinstance(edges, h5py.Group) and not len(edges["value"]):  # killed before its first snapshot
            if self.scene is None:
                raise ValueError(f"{str(self.path)!r}: box/edges in {self.particles.name} has no rows")
            return Box.of(self.scene)
        edges = np.asarray(edges["value"][0] if isinstance(edges, h5py.Group) else edges[()], dtype=float)
        edges = np.broadcast_to(edges.reshape(-1) if edges.ndim else edges, (3,))
        if not np.allclose(edges, edges[0], rtol=1e-12):
            raise ValueError(f"{str(self.path)!r}: box edges {edges.tolist()} are not a cube")
        boundary = [_text(b) for b in box.attrs.get("boundary", ["periodic"] * 3)]
        return Box(float(edges[0]), periodic_z=boundary[-1] == "periodic")

    # ------------------------------------------------------------- time series
    @_reading
    def observable_names(self) -> list[str]:
        return sorted(self.file["observables"]) if "observables" in self.file else []

    @_reading
    def observable(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(time [time], value) of an observable; rows of an unfinished write are dropped."""
        try:
            group = self.file["observables"][name]
        except KeyError:
            raise ValueError(f"{str(self.path)!r}: no observable {name!r}; has {self.observable_names()}") from None
        k = min(len(group["time"]), len(group["value"]), len(group["step"]))
        return group["time"][:k], group["value"][:k]

    # ------------------------------------------------------------- snapshots
    def _element(self, name: str):
        if name not in self.particles:
            raise ValueError(f"{str(self.path)!r}: no {name} in {self.particles.name}")
        return self.particles[name]

    @property
    @_reading
    def snapshot_count(self) -> int:
        element = self._element("position")
        if isinstance(element, h5py.Dataset):
            return 1
        return min(len(element["value"]), len(element["time"]))

    @_reading
    def snapshot_times(self) -> np.ndarray:
        element = self._element("position")
        if isinstance(element, h5py.Dataset):
            return np.zeros(1)
        return element["time"][: self.snapshot_count]

    def _frame(self, name: str, index: int) -> tuple[np.ndarray, int, float]:
        element = self._element(name)
        if isinstance(element, h5py.Dataset):
            return np.asarray(element[()]), 0, 0.0
        values = element["value"]
        step = int(element["step"][index]) if "step" in element else 0
        time = element["time"][index] if "time" in element else 0.0
        return np.asarray(values[index]), step, float(np.asarray(time).reshape(-1)[0])

    @_reading
    def snapshot(self, index: int = -1) -> State:
        """The state at snapshot `index` (negative counts from the end)."""
        count = self.snapshot_count
        if not -count <= index < count:
            raise ValueError(f"snapshot {index} out of range: {str(self.path)!r} has {count} snapshot(s)")
        index %= count
        positions, step, time = self._frame("position", index)
        velocities, _, _ = self._frame("velocity", index)
        box = self.box()
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise ValueError(f"{str(self.path)!r}: positions of shape {positions.shape}; expected (N, 3)")
        if velocities.shape != positions.shape:
            raise ValueError(
                f"{str(self.path)!r}: velocities of shape {velocities.shape} do not match positions {positions.shape}"
            )
        images = self._frame("image", index)[0] if "image" in self.particles else None
        bridges = np.zeros((0, 2), dtype=np.int64)
        if "connectivity/bridges" in self.file:
            pairs = self.file["connectivity/bridges/value"][index]
            bridges = pairs[(pairs != PAIR_FILL).all(axis=1)]
        if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(velocities))):
            raise ValueError(f"{str(self.path)!r}: snapshot {index} holds NaN or infinite positions/velocities")
        if len(positions) and np.abs(positions).max() >= 2.0**52 * box.length:
            raise ValueError(f"{str(self.path)!r}: snapshot {index} holds positions beyond 2^52 box lengths, where "
                             "float64 no longer resolves the box")
        positions, shift = box.wrap(positions)
        images = shift if images is None else images + shift
        extra = self._counters(step)
        return State(positions, velocities, box.length, images, bridges, time, step, **extra)

    def _counters(self, step: int) -> dict:
        """Rupture count, dissipated energy and the MD's core stiffness at `step`, where the file has them."""
        out = {}
        for name, key, cast in (("rupture_count", "ruptures", int), ("dissipated_energy", "dissipated", float),
                                ("stiffness", "stiffness", float)):
            if "observables" in self.file and name in self.file["observables"]:
                group = self.file["observables"][name]
                hits = np.flatnonzero(group["step"][:] == step)
                if len(hits):
                    out[key] = cast(group["value"][hits[-1]])
        return out


def _open_for_reading(path: Path) -> h5py.File:
    """`path` opened read-only with h5py's default file locking, so that a plain
    ``h5py.File(path, "r")`` in the same process opens it too; without a lock where another
    writer holds one (a run still being written reads up to its last flush)."""
    try:
        return h5py.File(path, "r")
    except FileNotFoundError:
        raise
    except OSError as err:
        if "lock" not in str(err).lower():
            raise
        return h5py.File(path, "r", locking=False)


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray) and value.dtype.kind == "S":
        return [v.decode() for v in value]
    return value


def read_initial_state(path: str | Path, scene: Scene, index: int = 0,
                       min_distance: float = DIAMETER * (1 - 1e-9)) -> State:
    """The state at snapshot `index` of an H5MD file, checked against `scene`.

    Raises `ValueError` when the particle count or box differs from the scene's, when
    two centres are closer than `min_distance` [d], or a centre lies beyond a wall.
    """
    with RunFile(path) as run:
        state = run.snapshot(index)
        box = run.box()
    if state.n_particles != scene.n_particles:
        raise ValueError(
            f"--initial {str(path)!r}: {state.n_particles} particles; the scene has system.n_particles = "
            f"{scene.n_particles}"
        )
    if not np.isclose(box.length, scene.box_length, rtol=1e-9):
        raise ValueError(
            f"--initial {str(path)!r}: box edge {box.length:.10g}; the scene's N and volume_fraction give "
            f"{scene.box_length:.10g}"
        )
    box = Box.of(scene)
    overlapping = box.pairs_within(state.positions, min_distance)
    if len(overlapping):
        i, j = overlapping[0]
        raise ValueError(
            f"--initial {str(path)!r}: {len(overlapping)} pair(s) closer than {min_distance:.6g} d "
            f"(overlapping cores), e.g. particles {i} and {j}"
        )
    z = state.positions[:, 2]
    if not box.periodic_z and ((z < box.wall_low - 1e-9).any() or (z > box.wall_high + 1e-9).any()):
        raise ValueError(
            f"--initial {str(path)!r}: centres beyond the walls; allowed is {box.wall_low} <= z <= {box.wall_high:.10g}"
        )
    state.bridges = normalise_pairs(state.bridges)
    return state
