"""Willett's capillary force for equal spheres, normalised to the scene's dE.

f = 1 / (1 + 1.05 S + 2.5 S^2), S = (r - d) / lambda, the shape of Willett et al.,
Langmuir 16, 9396 (2000) for spheres of radius R = d/2, with lambda = (V / R)^(1/2) and
the bridge volume V from the rupture criterion d_c - d = V^(1/3) (Lian et al. 1993, zero
contact angle).
"""

import math

from ...units import DIAMETER
from .films import distances_below_rupture

NAME = "willett"
SUMMARY = "f = 1 / (1 + 1.05 S + 2.5 S^2), S = (r - d) / lambda: Willett's shape, V^(1/3) = d_c - d"
USES_WIDTH = False
FLAT = False
JUMPS = True
KIND = "force"
CONSTANTS = ("length", "scale")
"""lambda [d] and 2 lambda / q, ``p.law.length`` and ``p.law.scale`` at launch."""
distances = distances_below_rupture
DEFAULT_SHELL_WIDTH = {"thin": 0.02, "thick": 0.02}
"""w [d] without md.shell_width, at most (d_c - d) / 2: the thick film's pull starts at d_c - w."""
STEPS_PER_CONTACT = 120
"""The default step, dt = t_c / 120: the cheapest of t_c / 30, 60, 120, 240 whose two-body
rupture error stays within 3e-4 dE from the threshold to the speed 10, head-on, both films
(validation/work_precision/two_body.md)."""
STEEP_STEPS = 25
"""The default step crosses `steep_length` in at least 25 steps at the impact speed 10
(`wetmd.md.model.IMPACT_SPEED`): the error grows as (v dt / steep_length)^2, and the
shorter bridges are steeper (validation/work_precision)."""

A = 1.05
B = 2.5
Q = math.sqrt(4.0 * B - A**2)


def length(rupture_distance: float) -> float:
    """lambda = (V / R)^(1/2) [d] with V = (d_c - d)^3 and R = d / 2."""
    return math.sqrt((rupture_distance - DIAMETER) ** 3 / (DIAMETER / 2.0))


def profile(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    s = (r - DIAMETER) / length(rupture_distance)
    return 1.0 / (1.0 + A * s + B * s * s)


def cumulative(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    lam = length(rupture_distance)
    s = (r - DIAMETER) / lam
    return lam * 2.0 / Q * (math.atan((2.0 * B * s + A) / Q) - math.atan(A / Q))


def steep_length(rupture_distance: float, formation_distance: float, shell_width: float,
                 contact_angle: float) -> float | None:
    """The shortest length over which the law's force changes [d]: lambda."""
    return length(rupture_distance)


def launch_constants(rupture_distance: float, contact_angle: float) -> dict[str, float]:
    """The law's launch constants (`CONSTANTS`): lambda [d] and 2 lambda / q."""
    lam = length(rupture_distance)
    return {"length": lam, "scale": lam * 2.0 / Q}


def warp_functions(T, P, D: float):
    """(profile, cumulative) as Warp functions of (r, p), r within [r_f, r_r]; lambda and
    2 lambda / q reach them as ``p.law.length`` and ``p.law.scale``."""
    import warp as wp

    SLOPE, OFFSET = 2.0 * B, math.atan(A / Q)

    @wp.func
    def willett_profile(rc: T, p: P):
        s = (rc - T(D)) / p.law.length
        return T(1.0) / (T(1.0) + T(A) * s + T(B) * s * s)

    @wp.func
    def willett_cumulative(rc: T, p: P):
        s = (rc - T(D)) / p.law.length
        return p.law.scale * (wp.atan((T(SLOPE) * s + T(A)) / T(Q)) - T(OFFSET))

    return willett_profile, willett_cumulative
