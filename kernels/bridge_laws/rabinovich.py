"""Rabinovich et al.'s capillary force between equal spheres, with Lian et al.'s rupture
distance: a bridge given by its liquid volume V, surface tension gamma and contact angle
theta.

Rabinovich, Esayanur & Moudgil, Langmuir 21, 10992 (2005), sphere-sphere, neglecting the
filling-angle term: F = 2 pi R gamma cos(theta) / (1 + D / (2 d_sp)), with the gap
D = r - d, the immersion depth d_sp = (D / 2) (-1 + (1 + 2 V / (pi R D^2))^(1/2)) and R = d/2.
That is F = 2 pi R gamma cos(theta) f(D) with

    f = 1 - D / (D^2 + a^2)^(1/2),    a^2 = 2 V / (pi R),

f(0) = 1 at contact; its integral Phi(D) = D - (D^2 + a^2)^(1/2) + a. The bridge ruptures at
the gap D_c = (1 + theta / 2) V^(1/3) (Lian, Thornton & Adams, J. Colloid Interface Sci.
161, 138 (1993); theta in radians), where F is still finite: a force jump, like Willett's.

In the MD the profile is normalised to the scene's dE like every law (`wetmd.kernels.laws`);
V follows from d_c and theta by Lian's rule. A scene that gives the bridge itself
(``capillary.bridge_volume``, ``surface_tension``, ``contact_angle``) takes d_c =
d + D_c and dE = 2 pi R gamma cos(theta) Phi(D_c) from here (`physical_bridge`), the work to
pull a bridge formed at contact apart: the event-driven square well of the same bridge.
"""

import math

from ...units import DIAMETER
from .films import distances_below_rupture

NAME = "rabinovich"
SUMMARY = ("f = 1 - D / (D^2 + a^2)^(1/2), D = r - d, a^2 = 2 V / (pi R): Rabinovich et al.'s force, "
           "D_c = (1 + theta/2) V^(1/3) (Lian et al.)")
USES_WIDTH = False
FLAT = False
JUMPS = True
KIND = "force"
CONSTANTS = ("length",)
"""a [d], ``p.law.length`` at launch."""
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

RADIUS = DIAMETER / 2.0
"""R of each sphere [d]."""


def volume(rupture_distance: float, contact_angle: float) -> float:
    """V [d^3] of the bridge that ruptures at `rupture_distance` [d] (Lian's rule), theta [rad]."""
    return ((rupture_distance - DIAMETER) / (1.0 + contact_angle / 2.0)) ** 3


def length(rupture_distance: float, contact_angle: float) -> float:
    """a = (2 V / (pi R))^(1/2) [d] of the bridge that ruptures at `rupture_distance`."""
    return math.sqrt(2.0 * volume(rupture_distance, contact_angle) / (math.pi * RADIUS))


def profile(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    gap = r - DIAMETER
    return 1.0 - gap / math.hypot(gap, length(rupture_distance, contact_angle))


def cumulative(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    gap, a = r - DIAMETER, length(rupture_distance, contact_angle)
    return gap - math.hypot(gap, a) + a


def steep_length(rupture_distance: float, formation_distance: float, shell_width: float,
                 contact_angle: float) -> float | None:
    """The shortest length over which the law's force changes [d]: a = (2 V / (pi R))^(1/2)."""
    return length(rupture_distance, contact_angle)


def launch_constants(rupture_distance: float, contact_angle: float) -> dict[str, float]:
    """The law's launch constants (`CONSTANTS`): a [d]."""
    return {"length": length(rupture_distance, contact_angle)}


def physical_bridge(bridge_volume: float, surface_tension: float, contact_angle: float) -> tuple[float, float]:
    """(d_c [d], dE [energy]) of a bridge of volume V [d^3], surface tension gamma
    [energy / d^2] and contact angle theta [rad]: d_c = d + (1 + theta / 2) V^(1/3) and
    dE = 2 pi R gamma cos(theta) Phi(D_c), the work of Rabinovich's force from contact to
    rupture."""
    rupture_distance = DIAMETER + (1.0 + contact_angle / 2.0) * bridge_volume ** (1.0 / 3.0)
    work = cumulative(rupture_distance, rupture_distance, 0.0, contact_angle)
    return rupture_distance, 2.0 * math.pi * RADIUS * surface_tension * math.cos(contact_angle) * work


def warp_functions(T, P, D: float):
    """(profile, cumulative) as Warp functions of (r, p), r within [r_f, r_r]; a reaches
    them as ``p.law.length``."""
    import warp as wp

    @wp.func
    def rabinovich_profile(rc: T, p: P):
        gap = rc - T(D)
        return T(1.0) - gap / wp.sqrt(gap * gap + p.law.length * p.law.length)

    @wp.func
    def rabinovich_cumulative(rc: T, p: P):
        gap = rc - T(D)
        return gap - wp.sqrt(gap * gap + p.law.length * p.law.length) + p.law.length

    return rabinovich_profile, rabinovich_cumulative
