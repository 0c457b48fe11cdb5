"""The shell law: a smooth bump on the shell [r_r - w, r_r]; the square well as w -> 0.

f = sin^2(pi x), x = (r - r_r + w) / w: zero force from d (or r_f) to r_r - w, a continuous
force on the shell (bound pairs conserve energy). By default the shell lies outside the
scene's d_c, r_r = d_c + w (`wetmd.md.model.MDModel`).
"""

import math

NAME = "shell"
SUMMARY = "f = sin^2(pi x) on the shell [r_r - w, r_r] (outside d_c by default); the square well as w -> 0"
USES_WIDTH = True
FLAT = True
JUMPS = False
STEPS_PER_CONTACT = 120
"""The default step, dt = t_c / 120: the cheapest of t_c / 30, 60, 120, 240 whose two-body
rupture error stays within 3e-4 dE at six speeds from the threshold to 10 (head-on, both
films; validation/work_precision/two_body.md): the bump's error: 6.7e-3 / 4.2e-2 dE (thin /
thick) at t_c / 30, 6.6e-5 / 2.9e-4 at t_c / 120."""
STEEP_STEPS = 16
"""The default step crosses the bump, w, in at least 16 steps at the impact speed 10
(`wetmd.md.model.IMPACT_SPEED`) where t_c / 120 would not (the narrow shells of short
bridges: w = 0.005 at d_c = 1.01, 5.6e-4 dE at t_c / 120, 9.5 steps; the default thick
film's 0.01, 19 steps at t_c / 120, stays at 2.9e-4)."""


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


def launch_constants(rupture_distance: float, contact_angle: float) -> tuple[float, float]:
    """The law's two launch constants (``p.law_length``, ``p.law_scale``): none."""
    return 0.0, 0.0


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
