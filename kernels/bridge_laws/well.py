"""The well law: no force at all; the event-driven square well applied inside the step.

A bridged pair reaching d_c outward ruptures if its normal kinetic energy there exceeds
dE (leaving with exactly dE less of it) and is otherwise reflected; the events are found
and applied by `wetmd.kernels.forces.well_kernels`. Its profile and cumulative work are
zero (`wetmd.kernels.laws.bridge_constants` gives it no force scale).
"""

from ...units import DIAMETER

NAME = "well"
SUMMARY = "no force: the square well's rule at d_c inside the step (radial energy decides, exactly dE)"
USES_WIDTH = False
FLAT = True
JUMPS = False
KIND = "events"
CONSTANTS = ()
DEFAULT_SHELL_WIDTH = {"thin": 0.0, "thick": 0.0}
"""No shell: the rule acts at d_c itself."""
STEPS_PER_CONTACT = 30
"""The default step, dt = t_c / 30: the cheapest of t_c / 30, 60, 120, 240 whose two-body
rupture error stays within 3e-4 dE from the threshold to the speed 10, head-on, both films
(validation/work_precision/two_body.md)."""
STEEP_STEPS = None
"""No force: no steep part for the step to resolve."""


def profile(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    return 0.0


def cumulative(r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
    return 0.0


def steep_length(rupture_distance: float, formation_distance: float, shell_width: float,
                 contact_angle: float) -> float | None:
    """The shortest length over which the law's force changes [d]: none (no force)."""
    return None


def distances(film: str, rupture_distance: float, shell_width: float, md: dict) -> tuple[float, float, float]:
    """(formation, rupture distance, shell width) [d]: the event-driven square well's, no
    shell; the thin film forms its bridges at contact, the thick film at d_c."""
    return (DIAMETER if film == "thin" else rupture_distance), rupture_distance, 0.0


def launch_constants(rupture_distance: float, contact_angle: float) -> dict[str, float]:
    """The law's launch constants (``p.law``, `CONSTANTS`): none."""
    return {}


def warp_functions(T, P, D: float):
    """(profile, cumulative) as Warp functions of (r, p): zero."""
    import warp as wp

    @wp.func
    def well_profile(rc: T, p: P):
        return T(0.0)

    @wp.func
    def well_cumulative(rc: T, p: P):
        return T(0.0)

    return well_profile, well_cumulative
