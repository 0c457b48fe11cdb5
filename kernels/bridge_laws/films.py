"""Where a law's bridge forms and ruptures for a film, shared by the laws that keep the
scene's d_c as their rupture distance."""

from ...units import DIAMETER


def formation_inside(film: str, rupture_distance: float, shell_width: float) -> float:
    """The formation distance r_f [d] of a law whose attraction lies below its rupture
    distance r_r: at contact, d, for the thin film; at r_r - w for the thick film."""
    return DIAMETER if film == "thin" else rupture_distance - shell_width


def distances_below_rupture(film: str, rupture_distance: float, shell_width: float,
                            md: dict) -> tuple[float, float, float]:
    """(formation, rupture distance, shell width) [d] for `film` at the scene's d_c of a law
    whose attraction lies below d_c (`BridgeLaw.distances`): the thick film's bridge formed
    at d_c - w."""
    return formation_inside(film, rupture_distance, shell_width), rupture_distance, shell_width
