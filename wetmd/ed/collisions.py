"""Outcomes of the hysteretic square well (docs/model.md), for two equal masses m.

Each function takes the unit vector ``n`` from particle i to particle j and the
normal relative speed ``vn = (v_j - v_i) . n`` [d/time] and returns ``dvn``, the
change of the normal relative speed. Velocities then change by
``v_i -= dvn/2 n`` and ``v_j += dvn/2 n``: total momentum is unchanged and the
tangential relative velocity is untouched.
"""

from __future__ import annotations

import math

from ..units import REDUCED_MASS


def core_collision(vn: float, restitution: float = 1.0) -> float:
    """Hard-core impact at r = d of an approaching pair (vn < 0): vn -> -e vn.

    The kinetic energy lost is mu vn^2 (1 - e^2) / 2 (zero for e = 1).
    """
    return -(1.0 + restitution) * vn


def well_edge(vn: float, rupture_energy: float) -> tuple[float, bool]:
    """A bridged pair separating through r = d_c (vn > 0).

    With normal kinetic energy mu vn^2 / 2 above dE the bridge ruptures and
    mu vn'^2 / 2 = mu vn^2 / 2 - dE; otherwise the pair is reflected, vn -> -vn,
    and stays bridged. Returns (dvn, ruptured).
    """
    normal_energy = 0.5 * REDUCED_MASS * vn * vn
    if normal_energy > rupture_energy:
        return math.sqrt(vn * vn - 2.0 * rupture_energy / REDUCED_MASS) - vn, True
    return -2.0 * vn, False
