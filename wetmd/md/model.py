"""The MD model: every parameter of a Warp MD run, resolved once from a scene.

`MDModel.of(scene)` fills in the defaults that depend on other keys (the time step
from the contact time, the shell width from d_c, the formation distance from the
film model) and derives the force constants, so that a run is described by one
frozen object:

* `features` are what the kernels specialise on at compile time (precision, walls or
  periodic, wet or dry, film, force law, core law); every float reaches them at launch
  (`wetmd.kernels.md.params_struct`), so runs that differ in N, phi, d_c, dE, stiffness,
  dt or shell width share compiled code;
* `metadata()` is written whole into the run file (``/parameters/wetmd``, keys
  ``md_model.<field>``) and decides whether a finished run can be reused
  (`wetmd.runner.is_complete`).

Units: lengths [d], energies [dE], times [tau], stiffness [dE / d^2].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..kernels.bridge_laws import law as bridge_law
from ..kernels.features import Features
from ..kernels.geometry import MAX_PARTICLES
from ..kernels.laws import bridge_constants, contact_time, default_shell_width
from ..records import FileRecord
from ..scene import Scene
from ..units import DIAMETER, MASS

IMPACT_SPEED = 10.0
"""[d / tau] The relative speed the scene's core and step are set for: the default core
overlaps by 2 % at it, the contact time is that of an impact at it, and the default step
resolves a law's steepest part at it (`default_dt`)."""
DT_PER_CONTACT = 30
"""Default steps per core contact of a dry gas: dt = contact_time / 30 (validation/work_precision);
a wet gas takes its force law's (`default_dt`: `STEPS_PER_CONTACT` and `STEEP_STEPS` in
`wetmd.kernels.bridge_laws`)."""
NO_LIMIT = 1 << 30
"""The level limit of a law that sets none (`law_level_limit`)."""
MIN_SHELL_STEPS = 8
"""The adaptive stiffness never lengthens dt beyond what lets a pair escaping its bridge,
at (2 dE / mu)^(1/2), cross the law's steepest part (`MDModel.law_level_limit`) in this
many steps (the measurements that set it: validation/work_precision)."""


def default_dt(force_law: str, wet: bool, contact_time: float, steep_length: float | None) -> float:
    """The default time step [tau]: the contact time over the force law's steps per contact
    in a wet gas (its two-body error within 3e-4 dE at that step at the default d_c),
    DT_PER_CONTACT in a dry one; and, for a law whose error grows with (v dt / steep)^2,
    short enough that a pair at IMPACT_SPEED crosses its `steep_length` (shorter the
    shorter the bridge) in its STEEP_STEPS."""
    if not wet:
        return contact_time / DT_PER_CONTACT
    law = bridge_law(force_law)
    dt = contact_time / law.STEPS_PER_CONTACT
    if law.STEEP_STEPS is not None and steep_length is not None:
        dt = min(dt, steep_length / (law.STEEP_STEPS * IMPACT_SPEED))
    return dt


def half_list(choice: str, device: str) -> bool:
    """``md.neighbor_list``: "auto" is the half list on the CPU (its kernels run one thread
    after the other, so a pair's force can go to both particles) and the full list on CUDA;
    "half" on CUDA is refused (its threads would race on the partner's force)."""
    if choice == "half" and device != "cpu":
        raise ValueError(f"md.neighbor_list = 'half' with md.device = {device!r}: the half list is for the CPU; "
                         "allowed on CUDA: 'auto' or 'full'")
    return choice == "half" or (choice == "auto" and device == "cpu")


def check(scene: Scene) -> None:
    """The MD's own checks of a scene, each a ValueError naming the key, the value and what
    is allowed (the scene checks what both engines read; `MDModel.of` calls this)."""
    md = scene["md"]
    if scene["contact"]["restitution"] != 1.0:
        raise ValueError(
            f"contact.restitution = {scene['contact']['restitution']!r}: the MD engine has elastic cores "
            "only (allowed: 1.0); use --engine ed for restitution < 1"
        )
    if md["shell_width"] is not None and md["shell_width"] >= scene.rupture_distance - DIAMETER:
        raise ValueError(
            f"md.shell_width = {md['shell_width']!r}: must be below rupture_distance - 1 = "
            f"{scene.rupture_distance - DIAMETER:.6g}"
        )
    t_c = contact_time(md["stiffness"], md["core"])
    if md["dt"] is not None and md["dt"] > t_c / 10.0:
        raise ValueError(
            f"md.dt = {md['dt']!r}: too large for the contact time {t_c:.4g}; "
            f"allowed is dt <= {t_c / 10:.4g} (contact_time / 10)"
        )
    reach = scene.rupture_distance + md["skin"]
    if reach >= scene.box_length / 2.0:
        raise ValueError(
            f"system.n_particles = {scene.n_particles}: box length {scene.box_length:.4g} is too small for "
            f"the neighbour reach rupture_distance + md.skin = {reach:.4g}; allowed is L > 2 * {reach:.4g}: "
            "add particles or lower volume_fraction"
        )
    if scene.n_particles > MAX_PARTICLES:
        raise ValueError(
            f"system.n_particles = {scene.n_particles}: the MD engine holds at most {MAX_PARTICLES} particles "
            "(a neighbour-list slot keeps its partner's index in 26 bits beside the pair's periodic image)"
        )


@dataclass(frozen=True)
class MDModel(FileRecord):
    """Resolved parameters of one MD run (see the module docstring)."""

    PREFIX = "md_model."

    precision: str
    periodic_z: bool
    wet: bool
    film: str
    force_law: str
    core: str
    device: str
    length: float
    stiffness: float
    rupture_distance: float  # where the MD's bridges rupture: d_c, or d_c + w with the shell law's shell outside
    rupture_energy: float
    contact_angle: float  # theta [rad] (capillary.contact_angle): shapes the Rabinovich law only
    formation_distance: float
    shell_width: float
    phi_formation: float
    capillary_scale: float
    contact_time: float
    dt: float
    skin: float
    list_radius: float
    max_neighbors: int
    max_bridges: int
    spatial_sort: bool
    half_list: bool  # each pair once, in its smaller slot's row (the CPU); CUDA's threads need the full list
    adaptive_stiffness: bool
    adaptive_floor: float  # [dE]
    reference_temperature: float  # T0 [dE]: the stiffness and dt above are set for it
    min_shell_steps: int = MIN_SHELL_STEPS  # the adaptive rule's shell limit (recorded: a rerun sees a change)
    level: int = 0  # the stiffness is the scene's / 2^level, dt the scene's * 2^(level/2)

    @classmethod
    def of(cls, scene: Scene) -> "MDModel":
        md, capillary = scene["md"], scene["capillary"]
        wet = scene.rupture_energy > 0
        check(scene)
        dc = scene.rupture_distance
        width = md["shell_width"] if md["shell_width"] is not None else default_shell_width(
            capillary["film"], md["force_law"], dc)
        formation, dc, width = bridge_law(md["force_law"]).distances(capillary["film"], dc, width, md)
        angle = math.radians(capillary["contact_angle"])
        phi_f, scale = bridge_constants(md["force_law"], dc, width, formation, scene.rupture_energy, angle) if wet \
            else (0.0, 0.0)
        t_c = contact_time(md["stiffness"], md["core"])
        steep = bridge_law(md["force_law"]).steep_length(dc, formation, width, angle) if wet else None
        return cls(
            precision=md["precision"], periodic_z=scene.periodic_z, wet=wet, film=capillary["film"],
            force_law=md["force_law"], core=md["core"], device=md["device"], length=scene.box_length,
            stiffness=md["stiffness"], rupture_distance=dc, rupture_energy=scene.rupture_energy, contact_angle=angle,
            formation_distance=formation, shell_width=width, phi_formation=phi_f, capillary_scale=scale,
            contact_time=t_c,
            dt=md["dt"] if md["dt"] is not None else default_dt(md["force_law"], wet, t_c, steep), skin=md["skin"],
            list_radius=(dc if wet else DIAMETER) + md["skin"], max_neighbors=md["max_neighbors"],
            max_bridges=md["max_bridges"], spatial_sort=md["spatial_sort"],
            half_list=half_list(md["neighbor_list"], md["device"]),
            adaptive_stiffness=md["adaptive_stiffness"], adaptive_floor=md["adaptive_floor"],
            reference_temperature=scene["system"]["temperature"],
        )

    @property
    def features(self) -> Features:
        """What the generated code depends on, one compiled variant per distinct value. The
        film model is not among them (it only sets the formation distance, a launch
        parameter), nor is the force law of a dry gas."""
        return Features(self.precision, self.periodic_z, self.wet, self.force_law if self.wet else "none", self.core,
                        "half" if self.half_list else "full")

    @property
    def grid_dim(self) -> int:
        """Cells per edge of the list's cell grid: the largest count whose cells are at least
        twice the list radius, so that a particle's search visits 2^3 cells rather than 3^3
        (a cell visit costs more than the distance tests it saves); in a box under six list
        radii, cells of one radius (a search must not visit a cell twice)."""
        coarse = self._cells_per_edge(2.0 * self.list_radius)
        return coarse if coarse >= 3 else self._cells_per_edge(self.list_radius)

    @property
    def cell_width(self) -> float:
        """The list's cell edge [d]: dim * width == L, so the grid tiles the periodic box."""
        return self.length / self.grid_dim

    @property
    def cell_width_inv(self) -> float:
        """1 / `cell_width` [1/d], rounded in the model's precision (the cells' index is
        floor(x * this), as a hash grid of that precision computes it)."""
        if self.precision == "float32":
            return float(np.float32(1.0) / np.float32(self.cell_width))
        return 1.0 / self.cell_width

    @property
    def sort_grid_dim(self) -> int:
        """Cells per edge of the reorder's keys: cells of about one list radius (finer than
        the hash grid's: the clustered gas's force loop keeps the better locality)."""
        return self._cells_per_edge(self.list_radius)

    def _cells_per_edge(self, at_least: float) -> int:
        """The largest count of cells per box edge whose cells are at least `at_least` [d] (1 at the fewest)."""
        return max(1, int(self.length // at_least))

    @property
    def sort_cell_width(self) -> float:
        """The reorder's cell edge [d]."""
        return self.length / self.sort_grid_dim

    @property
    def rebuild_distance(self) -> float:
        """Displacement [d] since the last list build that triggers a rebuild: half the skin
        (as the list radius holds it: the reach subtracted back out)."""
        return 0.5 * (self.list_radius - (self.rupture_distance if self.wet else DIAMETER))

    def at_level(self, level: int) -> "MDModel":
        """The model with the core softened `level` times by 2: k / 2^level, and the time step
        and contact time longer by 2^(level/2), so that at speeds sqrt(2^level) times lower the
        deepest overlap and the steps per contact stay what they were (for either core law)."""
        scale = 2.0 ** (0.5 * (level - self.level))
        return replace(self, level=level, stiffness=self.stiffness * 2.0 ** (self.level - level),
                       dt=self.dt * scale, contact_time=self.contact_time * scale)

    def stiffness_level(self, temperature: float) -> int:
        """The level the adaptive rule asks for at temperature `temperature` [dE] (looked at
        every `wetmd.md.engine.ADAPT_STEPS` steps):
        k = k_scene * T_eff / T0 rounded down to a power of 2, T_eff = max(T, adaptive_floor *
        dE); never stiffer than the scene's, never softer than `law_level_limit` (the law's
        steepest part) allows.
        Hysteresis: from the current level the rule moves down only when T_eff has left it
        by more than a factor 2 (a fluctuating T does not toggle it). 0 when the rule is off
        or the gas is dry."""
        if not self.adaptive_stiffness or not self.wet:
            return 0
        effective = max(temperature, self.adaptive_floor * self.rupture_energy)
        target = max(0, math.floor(math.log2(self.reference_temperature / effective)))
        target = min(target, self.law_level_limit())
        return target if target > self.level or target < self.level - 1 else self.level

    def start_level(self, state) -> int:
        """The level a run from `state` starts at: that of the core stiffness the state
        records (`State.stiffness`: a continuation keeps its source's core) where it is the
        scene's over a power of 2, else the rule's at the state's temperature (its kinetic
        energy: an initial state's cores rarely touch). 0 when the rule is off or the gas is dry."""
        if not self.adaptive_stiffness or not self.wet:
            return 0
        if state.stiffness is not None and state.stiffness > 0:
            ratio = math.log2(self.stiffness / state.stiffness)
            if round(ratio) >= 0 and abs(ratio - round(ratio)) < 1e-9:
                return round(ratio)
        return self.stiffness_level(state.temperature())

    def law_level_limit(self) -> int:
        """The deepest level at which the law's steepest part, its `steep_length`, is still
        crossed in MIN_SHELL_STEPS steps at the escape speed (2 dE / mu)^(1/2), the speed at
        which bound pairs reach d_c; no limit for a law without a force."""
        length = bridge_law(self.force_law).steep_length(self.rupture_distance, self.formation_distance,
                                                         self.shell_width, self.contact_angle)
        if length is None:
            return NO_LIMIT
        escape = math.sqrt(2.0 * self.rupture_energy / (0.5 * MASS))
        level_zero_dt = self.dt / 2.0 ** (0.5 * self.level)
        steps = length / (escape * level_zero_dt)
        return max(0, math.floor(2.0 * math.log2(steps / self.min_shell_steps)))

    def steps_to(self, duration: float) -> int:
        """Steps of `dt` in `duration` [tau], rounded up."""
        return math.ceil(duration / self.dt)
