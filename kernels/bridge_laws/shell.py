"""The shell law: a smooth bump on the shell [r_r - w, r_r]; the square well as w -> 0.

f = sin^2(pi x), x = (r - r_r + w) / w: zero force from d (or r_f) to r_r - w, a continuous
force on the shell (bound pairs conserve energy). By default the shell lies outside the
scene's d_c, r_r = d_c + w (`wetmd.md.model.MDModel`).
"""

import math

from ...units import DIAMETER
from .films import formation_inside

NAME = "shell"
SUMMARY = "f = sin^2(pi x) on the shell [r_r - w, r_r] (outside d_c by default); the square well as w -> 0"
USES_WIDTH = True
FLAT = True
JUMPS = False
KIND = "force"
CONSTANTS = ()
DEFAULT_SHELL_WIDTH = {"thin": 0.02, "thick": 0.01}
"""w [d] without md.shell_width, at most (d_c - d) / 2; the thick film's narrower shell
keeps the cross-section near the square well's (validation/md_defaults)."""
STEPS_PER_CONTACT = 120
"""The default step, dt = t_c / 120: the cheapest of t_c / 30, 60, 120, 240 whose two-body
rupture error stays within 3e-4 dE from the threshold to the speed 10, head-on, both films
(validation/work_precision/two_body.md)."""
STEEP_STEPS = 16
"""The default step crosses `steep_length` in at least 16 steps at the impact speed 10
(`wetmd.md.model.IMPACT_SPEED`): the error grows as (v dt / steep_length)^2, and the
shorter bridges are steeper (validation/work_precision)."""


def profile(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    x = (r - rupture_distance + shell_width) / shell_width
    return math.sin(math.pi * x) ** 2 if x > 0 else 0.0


def cumulative(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    x = max((r - rupture_distance + shell_width) / shell_width, 0.0)
    return shell_width * (x / 2.0 - math.sin(2.0 * math.pi * x) / (4.0 * math.pi))


def steep_length(rupture_distance: float, formation_distance: float, shell_width: float,
                 contact_angle: float) -> float | None:
    """The shortest length over which the law's force changes [d]: the bump's width w."""
    return shell_width


def distances(film: str, rupture_distance: float, shell_width: float, md: dict) -> tuple[float, float, float]:
    """(formation, rupture distance, shell width) [d] for `film` at the scene's d_c. With
    ``md.thick_shell`` / ``md.thin_shell`` = "outside" (the defaults) the shell lies beyond
    d_c, rupture at d_c + w: the thick film forms at d_c as the event-driven model does, and
    every pair of an event-driven state (all within d_c) lies in the flat part, so a
    continuation from such a state holds no bridge energy the event-driven one does not.
    "inside": the shell ends at d_c, the thick film forming at d_c - w."""
    if md[f"{film}_shell"] == "outside":
        formation = rupture_distance if film == "thick" else DIAMETER
        return formation, rupture_distance + shell_width, shell_width
    return formation_inside(film, rupture_distance, shell_width), rupture_distance, shell_width


def launch_constants(rupture_distance: float, contact_angle: float) -> dict[str, float]:
    """The law's launch constants (``p.law``, `CONSTANTS`): none."""
    return {}


def warp_functions(T, P, D: float):
    """(profile, cumulative) as Warp functions of (r, p), r within [r_f, r_r]."""
    import warp as wp

    TWO_PI, FOUR_PI, PI = 2.0 * math.pi, 4.0 * math.pi, math.pi

    @wp.func
    def shell_profile(rc: T, p: P):
        if rc <= p.shell_start:
            return T(0.0)
        sx = wp.sin(T(PI) * (rc - p.shell_start) / p.shell_width)
        return sx * sx

    @wp.func
    def shell_cumulative(rc: T, p: P):
        x = wp.max((rc - p.shell_start) / p.shell_width, T(0.0))
        return p.shell_width * (T(0.5) * x - wp.sin(T(TWO_PI) * x) / T(FOUR_PI))

    return shell_profile, shell_cumulative
