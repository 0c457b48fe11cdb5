"""Scene: the validated parameters of one run, shared by both engines.

Units are the paper's dimensionless ones (see docs/model.md): particle diameter d = 1,
particle mass m = 1, rupture energy ``dE`` in energy units (1 by default), time in
``d sqrt(m / dE)``.

A scene is a TOML document of sections and keys, every key optional::

    [system]    n_particles, volume_fraction, temperature, boundaries, seed
    [capillary] film, rupture_distance, rupture_energy, bridge_volume, surface_tension, contact_angle
    [contact]   restitution
    [run]       t_end, t_unit, sample_interval, snapshots, checkpoint_every
    [md]        force_law, core, stiffness, shell_width, dt, skin, ...
    [ed]        cell_size

Every key is checked on load; a bad one is a ``ValueError`` that names the key,
the value and what is allowed. Derived quantities (box length, density, g(d), t0)
are computed here and nowhere else.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import tomli_w

from .kernels.bridge_laws import LAWS, rabinovich
from .units import DIAMETER, MASS

ENGINES = ("md", "ed")
"""The engines, the default first; each has the scene section of its name, which only it reads."""

MAX_SAMPLES = 10**7
"""Most observable samples one run may ask for."""

VALIDATED_TEMPERATURES = (10.0, 200.0)
"""Range of T0 / dE about the paper's T0 = 45 dE in which the early cooling law (which
takes T0 >> dE) holds and the studies' costs apply; a scene outside it says so
(`Scene.regime_note`)."""

RANDOM_INSERTION_LIMIT = 0.30
"""Largest volume fraction the random sequential insertion in `wetmd.initial` reaches
quickly (its jamming limit is about 0.38)."""


@dataclass(frozen=True)
class Key:
    """Schema of one scene key: its type, default and allowed values."""

    kind: type
    default: Any
    check: Callable[[Any], bool] | None = None
    allowed: str = ""
    choices: tuple[str, ...] = ()

    def validate(self, name: str, value: Any) -> Any:
        if self.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if value is None and self.default is None:
            return None
        if isinstance(value, bool) and self.kind is not bool or not isinstance(value, self.kind):
            raise ValueError(
                f"{name} = {value!r}: expected {self.kind.__name__}"
                + (f" ({self.allowed})" if self.allowed else "")
            )
        if self.choices and value not in self.choices:
            raise ValueError(f"{name} = {value!r}: allowed values are {', '.join(map(repr, self.choices))}")
        if self.check is not None and not self.check(value):
            raise ValueError(f"{name} = {value!r}: allowed is {self.allowed}")
        return value


def _positive(x):
    return math.isfinite(x) and x > 0


FORCE_LAWS = LAWS
"""The MD's bridge force laws (`wetmd.kernels.bridge_laws`, its registry), the default first."""


def _choice(default: str, *choices: str) -> Key:
    return Key(str, default, choices=(default, *choices))


SCHEMA: dict[str, dict[str, Key]] = {
    "system": {
        "n_particles": Key(int, 1000, lambda n: 2 <= n < 2**31, "an integer 2 <= n_particles < 2**31"),
        "volume_fraction": Key(
            float, 0.0195, lambda p: 0 < p <= RANDOM_INSERTION_LIMIT,
            f"0 < volume_fraction <= {RANDOM_INSERTION_LIMIT} (random insertion; close packing is 0.64)",
        ),
        "temperature": Key(float, 45.0, _positive, "a finite temperature > 0 [dE]"),
        "boundaries": _choice("walls-z", "periodic"),
        "seed": Key(int, 1, lambda s: 0 <= s < 2**63, "an integer 0 <= seed < 2**63"),
    },
    "capillary": {
        "film": _choice("thin", "thick"),
        "rupture_distance": Key(float, 1.07, lambda x: 1.0 < x <= 2.0, "1 < rupture_distance <= 2 [d]"),
        "rupture_energy": Key(float, 1.0, lambda x: math.isfinite(x) and x >= 0, "a finite energy >= 0 (0: dry)"),
        "bridge_volume": Key(float, 0.0, lambda v: math.isfinite(v) and v >= 0,
                             "a finite liquid volume >= 0 of one bridge [d^3]; > 0: a physical bridge, which sets "
                             "rupture_distance (Lian et al.) and rupture_energy (Rabinovich et al.)"),
        "surface_tension": Key(float, 0.0, lambda g: math.isfinite(g) and g >= 0,
                               "a finite surface tension >= 0 [energy / d^2] of a physical bridge"),
        "contact_angle": Key(float, 0.0, lambda a: 0 <= a < 90, "0 <= contact_angle < 90 [degrees]: of a "
                             "physical bridge, and the shape of the rabinovich law"),
    },
    "contact": {
        "restitution": Key(float, 1.0, lambda e: 0 < e <= 1, "0 < restitution <= 1"),
    },
    "run": {
        "t_end": Key(float, 1.0, _positive, "a finite time > 0 [t_unit]"),
        "t_unit": _choice("t0", "time"),
        "sample_interval": Key(float, 0.01, _positive, "a finite interval > 0 [t_unit], at most t_end"),
        "snapshots": Key(int, 6, lambda n: 0 <= n <= MAX_SAMPLES,
                         f"an integer 0 <= snapshots <= {MAX_SAMPLES}: full states, spread over the samples, the "
                         "first and last included"),
        "checkpoint_every": Key(int, 10, lambda n: 0 <= n < 2**63,
                                "an integer >= 0: samples between checkpoints (0: at exit only)"),
    },
    "md": {
        "force_law": _choice(*FORCE_LAWS),
        "core": _choice("linear", "hertz"),
        "stiffness": Key(float, 1.25e5, _positive, "a finite core stiffness > 0 [dE / d^2]"),
        "shell_width": Key(float, None, _positive,
                           "0 < shell_width < rupture_distance - 1 [d] (default min(0.02, or 0.01 for the thick "
                           "film's shell law, (rupture_distance - 1) / 2))"),
        "thick_shell": _choice("outside", "inside"),
        "thin_shell": _choice("outside", "inside"),
        "dt": Key(float, None, _positive, "a finite time step > 0, below contact_time / 10"),
        "skin": Key(float, 0.3, _positive, "a finite Verlet skin > 0 [d]"),
        "max_neighbors": Key(int, 48, lambda n: 1 <= n <= 4096, "an integer 1 <= max_neighbors <= 4096"),
        "max_bridges": Key(int, 16, lambda n: 1 <= n <= 4096, "an integer 1 <= max_bridges <= 4096"),
        "spatial_sort": Key(bool, True, None, "true or false: reorder the particles by cell at every tenth list rebuild"),
        "neighbor_list": _choice("auto", "half", "full"),
        "precision": _choice("float64", "float32"),
        "device": Key(str, "cpu", lambda s: s == "cpu" or s.startswith("cuda"), "'cpu', 'cuda' or 'cuda:N'"),
        "energy_tolerance": Key(float, 0.02, _positive, "a relative tolerance > 0 on E_kin + E_pot + E_diss"),
        "drift_tolerance": Key(float, 0.05, _positive,
                               "a tolerance > 0 on the balance's change over 0.25 t0 against the mean kinetic energy there"),
        "max_overlap": Key(float, 0.2, lambda x: 0 < x < 1, "0 < max_overlap < 1 [d]"),
        "adaptive_stiffness": Key(bool, True, None,
                                  "true or false: the core stiffness follows the temperature, k = stiffness * "
                                  "max(T, adaptive_floor * dE) / T0 in steps of 2, dt with it; every 1024 steps, "
                                  "each contact keeping the stiffness it began with"),
        "adaptive_floor": Key(float, 1.0, _positive,
                              "a temperature > 0 [dE] below which the stiffness no longer softens (bound pairs "
                              "vibrate at up to dE whatever T)"),
    },
    "ed": {
        "cell_size": Key(float, None, _positive, "a cell edge >= rupture_distance [d]"),
    },
}


class Scene:
    """Validated parameters of one run, section by section.

    ``scene["md"]["dt"]`` reads a value; derived quantities are properties.
    Create with `Scene.from_dict`, `Scene.load` or `Scene.default`.
    """

    def __init__(self, values: dict[str, dict[str, Any]]):
        self._values = values
        self._check_consistency()

    # ----------------------------------------------------------------- creation
    @classmethod
    def from_dict(cls, data: dict[str, Any] | None = None) -> "Scene":
        """Build a scene from nested dicts; missing keys take their defaults."""
        data = data or {}
        if not isinstance(data, dict):
            raise ValueError(f"scene: expected a table of sections, got {type(data).__name__}")
        _refuse_unknown(data, SCHEMA, "scene section(s)", "sections", lambda name: name)
        values: dict[str, dict[str, Any]] = {}
        for section, keys in SCHEMA.items():
            given = data.get(section, {})
            if not isinstance(given, dict):
                raise ValueError(f"[{section}] must be a table of keys, got {given!r}")
            _refuse_unknown(given, keys, "key(s)", f"keys of [{section}]", lambda name: f"{section}.{name}")
            values[section] = {
                name: key.validate(f"{section}.{name}", given.get(name, key.default))
                for name, key in keys.items()
            }
        return cls(values)

    @classmethod
    def default(cls) -> "Scene":
        """The default scene, what `wetmd run` runs without a scene file: the paper's
        thin-film gas (phi = 1.95 %, T0 = 45 dE, d_c = 1.07 d, walls in z) at N = 1000,
        to t0 (docs/model.md). A scene file fills the keys it leaves out from it."""
        return cls.from_dict({})

    @classmethod
    def from_toml(cls, text: str) -> "Scene":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ValueError(f"scene is not valid TOML: {err}") from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path: str | Path) -> "Scene":
        """Read a scene TOML file."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as err:
            raise ValueError(f"cannot read scene file {str(path)!r}: {err.strerror}") from None
        except UnicodeDecodeError:
            raise ValueError(f"scene file {str(path)!r} is not UTF-8 text") from None
        try:
            return cls.from_toml(text)
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None

    def with_overrides(self, assignments: list[str], source: str = "--set") -> "Scene":
        """A copy with ``section.key=value`` assignments applied (value parsed as TOML).

        `source` names where the assignments came from in error messages (the flag).
        """
        data = self.to_dict()
        for item in assignments:
            name, sep, raw = item.partition("=")
            section, dot, key = name.strip().partition(".")
            if not sep or not dot:
                raise ValueError(f"{source} {item!r}: expected section.key=value, e.g. system.n_particles=8192")
            if section not in SCHEMA or key not in SCHEMA[section]:
                known = ", ".join(f"{section}.{k}" for k in SCHEMA[section]) if section in SCHEMA else \
                    "sections " + ", ".join(SCHEMA)
                raise ValueError(f"{source} {item!r}: unknown key {name.strip()!r}; known are {known}")
            data.setdefault(section, {})[key] = _parse_value(raw.strip(), item, source)
        try:
            return Scene.from_dict(data)
        except ValueError as err:
            raise ValueError(f"{source}: {err}") from None

    def replace(self, **sections: dict[str, Any]) -> "Scene":
        """A copy with some keys changed: ``scene.replace(md={"dt": 1e-4})``."""
        data = self.to_dict()
        for section, keys in sections.items():
            data.setdefault(section, {}).update(keys)
        return Scene.from_dict(data)

    # ----------------------------------------------------------------- access
    def __getitem__(self, section: str) -> dict[str, Any]:
        return self._values[section]

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested dicts of every key that has a value (None values left out)."""
        return {s: {k: v for k, v in keys.items() if v is not None} for s, keys in copy.deepcopy(self._values).items()}

    def read_by(self, engine: str) -> dict[str, dict[str, Any]]:
        """`to_dict` without the section that only the other engine reads ("md" or "ed"):
        what a run of `engine` depends on (a new MD default leaves event-driven runs valid)."""
        if engine not in ENGINES:
            raise ValueError(f"engine {engine!r}: allowed values are {', '.join(map(repr, ENGINES))}")
        values = self.to_dict()
        for other in ENGINES:
            if other != engine:
                values.pop(other, None)
        return values

    def to_toml(self) -> str:
        """The scene as a TOML document (every key that has a value), via tomli-w."""
        return tomli_w.dumps(self.to_dict())

    def __eq__(self, other):
        return isinstance(other, Scene) and self.to_dict() == other.to_dict()

    def __repr__(self):
        s = self["system"]
        return f"Scene(N={s['n_particles']}, phi={s['volume_fraction']}, film={self['capillary']['film']!r})"

    # ----------------------------------------------------------------- derived
    @property
    def n_particles(self) -> int:
        return self["system"]["n_particles"]

    @property
    def rupture_energy(self) -> float:
        """Energy dE dissipated per bridge rupture [energy]: the key's, or a physical bridge's."""
        bridge = self.physical_bridge
        return bridge[1] if bridge else self["capillary"]["rupture_energy"]

    @property
    def rupture_distance(self) -> float:
        """Critical centre distance d_c at which a bridge ruptures [d]: the key's, or a physical bridge's."""
        bridge = self.physical_bridge
        return bridge[0] if bridge else self["capillary"]["rupture_distance"]

    @property
    def physical_bridge(self) -> tuple[float, float] | None:
        """(d_c [d], dE [energy]) a physical bridge implies (capillary.bridge_volume > 0:
        Lian et al.'s rupture distance and the work of Rabinovich et al.'s force from
        contact to rupture, `wetmd.kernels.bridge_laws.rabinovich`), None where the scene
        gives d_c and dE itself."""
        c = self["capillary"]
        if c["bridge_volume"] == 0:
            return None
        return rabinovich.physical_bridge(c["bridge_volume"], c["surface_tension"], math.radians(c["contact_angle"]))

    @property
    def periodic_z(self) -> bool:
        return self["system"]["boundaries"] == "periodic"

    @property
    def box_length(self) -> float:
        """Edge L of the cubic box [d], from N and phi = pi d^3 N / (6 L^3)."""
        s = self["system"]
        return (math.pi * DIAMETER**3 * s["n_particles"] / (6.0 * s["volume_fraction"])) ** (1.0 / 3.0)

    @property
    def number_density(self) -> float:
        """n = N / V [1 / d^3]."""
        return self.n_particles / self.box_length**3

    @property
    def contact_value(self) -> float:
        """Enskog pair correlation at contact, g(d) = (1 - phi/2) / (1 - phi)^3."""
        phi = self["system"]["volume_fraction"]
        return (1.0 - phi / 2.0) / (1.0 - phi) ** 3

    @property
    def cross_section(self) -> float:
        """Collision cross-section [d^2]: pi d^2 (thin film) or pi d_c^2 (thick film)."""
        reach = DIAMETER if self["capillary"]["film"] == "thin" else self.rupture_distance
        return math.pi * reach**2

    @property
    def t0(self) -> float:
        """Time at which the early cooling law T0 (1 - t/t0)^2 reaches zero (docs/model.md, Eq. 6).

        t0 = 3 sqrt(pi m T0) / (2 g(d) sigma n dE); infinite for a dry scene (dE = 0).
        """
        if self.rupture_energy == 0:
            return math.inf
        t_init = self["system"]["temperature"]
        return 3.0 * math.sqrt(math.pi * MASS * t_init) / (
            2.0 * self.contact_value * self.cross_section * self.number_density * self.rupture_energy
        )

    @property
    def energy_unit(self) -> str:
        """The unit of the scene's energies and temperature: dE, or gamma d^2 for a physical bridge."""
        return "gamma d^2" if self.physical_bridge else "dE"

    def temperature_in_dE(self) -> str:
        """T0 in the scene's energy unit and, for a physical bridge, in dE: one phrase."""
        t_init = self["system"]["temperature"]
        if not self.physical_bridge:
            return f"T0 = {t_init:.6g} dE"
        return f"T0 = {t_init:.6g} {self.energy_unit} = {t_init / self.rupture_energy:.4g} dE"

    def regime_note(self) -> str | None:
        """One line where T0 / dE lies outside `VALIDATED_TEMPERATURES` (None inside, and
        for a dry scene). Below, the early cooling law's T0 >> dE fails; above, a run to t0
        holds about T0 / dE collisions per particle (the collision rate goes as T^(1/2), t0
        as T0^(1/2) / dE), far more than the paper's gas, and no study was run there."""
        if self.rupture_energy == 0:
            return None
        ratio = self["system"]["temperature"] / self.rupture_energy
        low, high = VALIDATED_TEMPERATURES
        if ratio < low:
            return (f"T0 / dE = {ratio:.4g}, below {low:g}: the early cooling law and its t0 take T0 >> dE (each "
                    "collision's bridge ruptures); here many pairs stay bound, and t0, t_end and T/T0 read that law")
        if ratio > high:
            return (f"T0 / dE = {ratio:.4g}, above {high:g}: far from the paper's 45, where the model and its defaults "
                    f"were checked; a run to t0 costs about {ratio / 45:.2g} times the paper's gas per particle")
        return None

    @property
    def time_unit(self) -> float:
        """Length of one `run.t_unit` in simulation time."""
        return self.t0 if self["run"]["t_unit"] == "t0" else 1.0

    @property
    def t_end(self) -> float:
        """End of the run [time]."""
        return self["run"]["t_end"] * self.time_unit

    def sample_times(self, start: float = 0.0) -> list[float]:
        """Times [time] of the observable samples: 0, interval, ..., t_end.

        A run that continues a state at time `start` > 0 (a snapshot of another run)
        samples at `start` and then at those of these times that come after it.
        """
        n = max(1, round(self["run"]["t_end"] / self["run"]["sample_interval"]))
        times = [self.t_end * k / n for k in range(n + 1)]
        if start <= 0.0:
            return times
        later = [t for t in times if t > start + 1e-9 * self.t_end]
        if not later:
            next_end = math.floor(start * (1 + 1e-9) / self.time_unit) + 1  # the next whole run.t_unit
            raise ValueError(
                f"the initial state is at t = {start:.6g}, at or after the run's end run.t_end = "
                f"{self['run']['t_end']:g} {self['run']['t_unit']} (t = {self.t_end:.6g}): raise run.t_end, e.g. "
                f"--set run.t_end={next_end:g} (to t = {next_end * self.time_unit:.6g})"
            )
        return [start] + later

    def snapshot_times(self, start: float = 0.0) -> list[float]:
        """Times [time] of the full snapshots, ``run.snapshots`` of `sample_times` (`start`)
        spread evenly over them, the first and last included."""
        samples = self.sample_times(start)
        count = self["run"]["snapshots"]
        if count == 0:
            return []
        if count == 1:
            return [samples[-1]]
        picks = sorted({round(k * (len(samples) - 1) / (count - 1)) for k in range(count)})
        return [samples[k] for k in picks]

    # ----------------------------------------------------------------- checks
    def _check_consistency(self) -> None:
        """What both engines read, checked across keys (each engine checks its own section
        in its model: `wetmd.md.model.check`, `wetmd.ed.model.EDModel.of`)."""
        self._check_bridge()
        if self.rupture_energy == 0 and self["run"]["t_unit"] == "t0":
            raise ValueError(
                "run.t_unit = 't0' with capillary.rupture_energy = 0: t0 is infinite for a dry gas; "
                "use run.t_unit = 'time'"
            )
        if self["run"]["t_end"] / self["run"]["sample_interval"] > MAX_SAMPLES:
            raise ValueError(
                f"run.sample_interval = {self['run']['sample_interval']!r}: gives more than {MAX_SAMPLES} samples "
                f"up to run.t_end = {self['run']['t_end']!r}; allowed is sample_interval >= t_end / {MAX_SAMPLES}"
            )
        if self["run"]["sample_interval"] > self["run"]["t_end"]:
            raise ValueError(
                f"run.sample_interval = {self['run']['sample_interval']!r}: must be at most run.t_end = "
                f"{self['run']['t_end']!r}"
            )

    def _check_bridge(self) -> None:
        """A physical bridge (capillary.bridge_volume > 0) needs a surface tension, sets d_c
        and dE itself (their keys left at their defaults) and must give an allowed d_c."""
        c = self["capillary"]
        if c["bridge_volume"] == 0:
            return
        if c["surface_tension"] == 0:
            raise ValueError(f"capillary.bridge_volume = {c['bridge_volume']!r} needs capillary.surface_tension > 0 "
                             "[energy / d^2]")
        for name in ("rupture_distance", "rupture_energy"):
            if c[name] != SCHEMA["capillary"][name].default:
                raise ValueError(f"capillary.{name} = {c[name]!r} with capillary.bridge_volume = "
                                 f"{c['bridge_volume']!r}: the bridge sets {name} ({getattr(self, name):.6g}); "
                                 f"leave {name} out, or bridge_volume = 0 to give it")
        if not SCHEMA["capillary"]["rupture_distance"].check(self.rupture_distance):
            raise ValueError(f"capillary.bridge_volume = {c['bridge_volume']!r}: its rupture distance "
                             f"{self.rupture_distance:.6g} d is outside {SCHEMA['capillary']['rupture_distance'].allowed}")


def _parse_value(raw: str, item: str, source: str) -> Any:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        # bare words (film=thick) are taken as strings
        if raw and all(c.isalnum() or c in "-_:" for c in raw):
            return raw
        raise ValueError(f"{source} {item!r}: cannot parse the value {raw!r}") from None


def _refuse_unknown(given: dict, allowed: dict, what: str, allowed_what: str, shown) -> None:
    """A ValueError naming the entries of `given` not in `allowed` (each as `shown(name)`)."""
    unknown = set(given) - set(allowed)
    if unknown:
        raise ValueError(f"unknown {what} {sorted(shown(name) for name in unknown)}: allowed {allowed_what} are "
                         f"{list(allowed)}")
