"""Launch parameters of the MD kernels: one `@wp.struct` value carries every float.

The kernels specialise on structure only (`wetmd.md.model.MDModel.features`); the box
edge, stiffness, d_c, shell width, bridge constants, list radius and grid reach them at
launch in the `params_struct` of their precision, filled from an `MDModel` by
`fill_params`. Runs that differ in those values share compiled code, and a value may
change during a run (refill the struct and record the launches again).
"""

from functools import lru_cache

import warp as wp

from ..units import DIAMETER, REDUCED_MASS
from .bridge_laws import EVENTS, compiled_law, constants_struct

REACH_MARGIN = 1.0 + 1e-5
"""Relative margin of the squared reaches: a pair skipped on r^2 is beyond its reach even
after float32 rounding of r^2 and sqrt (so the skip changes no decision)."""

WELL_REACH_SQ = 1e30
"""The well's bridged reach (squared): every bridged pair beyond d_c is looked at, since
only its velocity decides whether it ruptures."""


def scalar_type(precision: str):
    """Warp's scalar of `precision` ('float64' or 'float32')."""
    return wp.float64 if precision == "float64" else wp.float32


def vector_type(precision: str):
    return wp.vec3d if precision == "float64" else wp.vec3f


def kernel_types(features):
    """(scalar, vector, params struct) of the kernels of a `Features`."""
    precision = features.precision
    return scalar_type(precision), vector_type(precision), params_struct(precision, compiled_law(features).NAME)


@lru_cache(maxsize=None)
def params_struct(precision: str, law: str):
    """The `@wp.struct` of launch parameters in `precision` for bridge law `law` (one class
    per pair): the shared fields, and the law's own constants as ``law``
    (`wetmd.kernels.bridge_laws.constants_struct`).

    Lengths [d], stiffness [dE/d^2], energies [dE]; `fill_params` fills it from a model.
    """
    T = scalar_type(precision)
    L = constants_struct(law, precision)

    @wp.struct
    class Params:
        length: T                # box edge L
        half_low: T              # lowest centre z with walls, d/2 (and 2 * d/2 for the reflection)
        two_low: T
        high: T                  # highest centre z with walls, L - d/2
        two_high: T
        stiffness: T             # k
        half_stiffness: T        # k / 2
        two_fifths_stiffness: T  # 2 k / 5
        rupture_distance: T      # d_c
        formation_distance: T    # r_f
        shell_width: T           # w
        shell_start: T           # d_c - w
        phi_formation: T         # Phi(r_f)
        capillary_scale: T       # dE / (Phi(d_c) - Phi(r_f))
        escape_speed_sq: T       # 2 dE / mu: the well's bridged pair ruptures if v_n^2 at d_c exceeds it
        free_reach_sq: T         # beyond sqrt of this (with a margin) an unbridged pair does nothing
        bridged_reach_sq: T      # beyond sqrt of this (with a margin) a bridged pair ruptures (the well: never
                                 # by position alone, its velocity decides)
        flat_low_sq: T           # a bridged pair with r^2 in (flat_low_sq, flat_high_sq) has no force, no
        flat_high_sq: T          # energy (the shell law between d and d_c - w, the well between d and d_c;
                                 # empty for the other laws)
        list_radius: T
        list_radius_sq: T
        rebuild_sq: T            # (skin / 2)^2
        cell_width_inv: T        # 1 / the list's cell edge (`MDModel.cell_width`)
        grid_dim: int            # the list's cells per box edge (`MDModel.grid_dim`)
        sort_cell_width: T       # the reorder's cells (`MDModel.sort_grid_dim`), not the list's
        sort_grid_dim: int
        max_neighbors: int
        max_bridges: int
        level: int               # the adaptive core's level now: k = the scene's / 2^level
        law: L                   # the law's own constants (its CONSTANTS, e.g. Willett's lambda)

    return Params


def fill_params(model, into=None):
    """The `params_struct` value of a `wetmd.md.model.MDModel`: a new one, or `into` (an
    existing value, filled in place, so that every holder of it sees the new values)."""

    law = compiled_law(model.features)
    p = params_struct(model.precision, law.NAME)() if into is None else into
    low, high = 0.5 * DIAMETER, model.length - 0.5 * DIAMETER
    free_reach = max(DIAMETER, model.formation_distance) if model.wet else DIAMETER
    shell_start = model.rupture_distance - model.shell_width
    events = model.wet and law.KIND == EVENTS
    flat = model.wet and law.FLAT and (events or shell_start > DIAMETER)
    bridged_reach_sq = WELL_REACH_SQ if events else model.rupture_distance**2 * REACH_MARGIN
    values = {
        "length": model.length, "half_low": low, "two_low": 2.0 * low, "high": high, "two_high": 2.0 * high,
        "stiffness": model.stiffness, "half_stiffness": 0.5 * model.stiffness,
        "two_fifths_stiffness": 0.4 * model.stiffness, "rupture_distance": model.rupture_distance,
        "formation_distance": model.formation_distance, "shell_width": model.shell_width,
        "shell_start": model.rupture_distance - model.shell_width, "phi_formation": model.phi_formation,
        "capillary_scale": model.capillary_scale,
        "escape_speed_sq": 2.0 * model.rupture_energy / REDUCED_MASS,
        "list_radius": model.list_radius,
        "free_reach_sq": free_reach**2 * REACH_MARGIN, "bridged_reach_sq": bridged_reach_sq,
        "flat_low_sq": DIAMETER**2 * REACH_MARGIN, "flat_high_sq": shell_start**2 / REACH_MARGIN if flat else 0.0,
        "list_radius_sq": model.list_radius * model.list_radius, "rebuild_sq": model.rebuild_distance ** 2,
        "cell_width_inv": model.cell_width_inv, "grid_dim": model.grid_dim,
        "sort_cell_width": model.sort_cell_width, "sort_grid_dim": model.sort_grid_dim,
        "max_neighbors": model.max_neighbors, "max_bridges": model.max_bridges, "level": model.level,
    }
    for name, value in values.items():
        setattr(p, name, value)
    for name, value in law.launch_constants(model.rupture_distance, model.contact_angle).items():
        setattr(p.law, name, value)
    return p
