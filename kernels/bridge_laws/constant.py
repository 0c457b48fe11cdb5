"""The constant law: f = 1, a constant force dE / (r_r - r_f) from formation to rupture."""

from ...units import DIAMETER
from .films import distances_below_rupture

NAME = "constant"
SUMMARY = "f = 1: a constant force dE / (r_r - r_f)"
USES_WIDTH = False
FLAT = False
JUMPS = True
KIND = "force"
CONSTANTS = ()
distances = distances_below_rupture
DEFAULT_SHELL_WIDTH = {"thin": 0.02, "thick": 0.02}
"""w [d] without md.shell_width, at most (d_c - d) / 2: the thick film's pull starts at d_c - w."""
STEPS_PER_CONTACT = 30
"""The default step, dt = t_c / 30: the cheapest of t_c / 30, 60, 120, 240 whose two-body
rupture error stays within 3e-4 dE from the threshold to the speed 10, head-on, both films
(validation/work_precision/two_body.md)."""
STEEP_STEPS = None
"""Exact at any step (piecewise quadratic): no steep part for the default step to resolve."""


def profile(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    return 1.0


def cumulative(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    return r - DIAMETER


def steep_length(rupture_distance: float, formation_distance: float, shell_width: float,
                 contact_angle: float) -> float | None:
    """The shortest length over which the law's force changes [d]: the length it pulls
    over, r_r - r_f (0.005 in the thick film at d_c = 1.01)."""
    return rupture_distance - formation_distance


def launch_constants(rupture_distance: float, contact_angle: float) -> dict[str, float]:
    """The law's launch constants (``p.law``, `CONSTANTS`): none."""
    return {}


def warp_functions(T, P, D: float):
    """(profile, cumulative) as Warp functions of (r, p), r within [r_f, r_r]."""
    import warp as wp

    @wp.func
    def constant_profile(rc: T, p: P):
        return T(1.0)

    @wp.func
    def constant_cumulative(rc: T, p: P):
        return rc - T(D)

    return constant_profile, constant_cumulative
