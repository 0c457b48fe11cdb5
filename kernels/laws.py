"""Force laws of the MD, as plain Python: their constants and their host-side reference.

The Warp code in `wetmd.kernels.md` evaluates the same formulas on the device; the
functions here give the normalisation constants it bakes in, and the reference the
tests compare the kernels against.

Core (r < d), overlap delta = d - r [d]:
  * linear: U = k delta^2 / 2, F = k delta;
  * hertz:  U = (2/5) k delta^(5/2), F = k delta^(3/2).

Capillary bridge, for a bridged pair only. The attraction acts between the
formation distance r_f (d for the thin film, d_c - w for the thick film) and the
rupture distance d_c. Each law is a non-negative profile f(r) with cumulative work
Phi(r) = int_d^r f, and the bridged potential is

    U_b(r) = dE (Phi(clamp(r, r_f, d_c)) - Phi(r_f)) / (Phi(d_c) - Phi(r_f)),

so U_b = 0 where the bridge forms (no jump in energy), U_b = dE from d_c on, and a
pair climbs exactly dE between formation and rupture; at rupture that dE leaves
as dissipated energy. The attractive force on each particle is
dU_b/dr = dE f(r) / (Phi(d_c) - Phi(r_f)) on [r_f, d_c], zero elsewhere. (A thick
film cannot let the attraction reach below r_f: a fixed potential would then take
less than dE between formation and rupture.)

  * shell:    f = sin^2(pi x), x = (r - d_c + w) / w in [0, 1]: a smooth bump in the
              shell [d_c - w, d_c] (continuous force: bound pairs conserve energy);
              the event-driven square well as w -> 0;
  * constant: f = 1 (a force dE / (d_c - r_f): dE / (d_c - d) for the thin film,
              dE / w in the shell for the thick film);
  * willett:  f = 1 / (1 + 1.05 S + 2.5 S^2), S = (r - d) / lambda, the shape of
              Willett et al., Langmuir 16, 9396 (2000) for equal spheres of radius R,
              with lambda = sqrt(V / R) and the bridge volume V from the rupture
              criterion d_c - d = V^(1/3) (Lian et al. 1993, zero contact angle).
"""

from __future__ import annotations

import math

from ..scene import DIAMETER, Scene

WILLETT_A = 1.05
WILLETT_B = 2.5
WILLETT_Q = math.sqrt(4.0 * WILLETT_B - WILLETT_A**2)


def willett_length(rupture_distance: float) -> float:
    """Willett's length lambda = sqrt(V / R) [d] with V = (d_c - d)^3 and R = d / 2."""
    return math.sqrt((rupture_distance - DIAMETER) ** 3 / (DIAMETER / 2.0))


def profile(law: str, r: float, rupture_distance: float, shell_width: float) -> float:
    """The dimensionless force profile f(r) of `law` on [d, d_c] (0 outside)."""
    if not DIAMETER <= r <= rupture_distance:
        return 0.0
    if law == "shell":
        x = (r - rupture_distance + shell_width) / shell_width
        return math.sin(math.pi * x) ** 2 if x > 0 else 0.0
    if law == "constant":
        return 1.0
    s = (r - DIAMETER) / willett_length(rupture_distance)
    return 1.0 / (1.0 + WILLETT_A * s + WILLETT_B * s * s)


def cumulative(law: str, r: float, rupture_distance: float, shell_width: float) -> float:
    """Phi(r) = integral of f from d to r [d], in closed form."""
    r = min(max(r, DIAMETER), rupture_distance)
    if law == "shell":
        x = max((r - rupture_distance + shell_width) / shell_width, 0.0)
        return shell_width * (x / 2.0 - math.sin(2.0 * math.pi * x) / (4.0 * math.pi))
    if law == "constant":
        return r - DIAMETER
    lam = willett_length(rupture_distance)
    s = (r - DIAMETER) / lam
    return lam * 2.0 / WILLETT_Q * (
        math.atan((2.0 * WILLETT_B * s + WILLETT_A) / WILLETT_Q) - math.atan(WILLETT_A / WILLETT_Q)
    )


def bridge_constants(scene: Scene) -> tuple[float, float]:
    """(Phi(r_f), dE / (Phi(d_c) - Phi(r_f))) for the scene's law and film model."""
    law, dc, w = scene["md"]["force_law"], scene.rupture_distance, scene.shell_width
    at_formation = cumulative(law, scene.formation_distance, dc, w)
    return at_formation, scene.rupture_energy / (cumulative(law, dc, dc, w) - at_formation)


def bridge_potential(scene: Scene, r: float) -> float:
    """U_b(r) [energy] of a bridged pair (reference for the tests)."""
    law, dc, w = scene["md"]["force_law"], scene.rupture_distance, scene.shell_width
    at_formation, scale = bridge_constants(scene)
    return scale * (cumulative(law, max(r, scene.formation_distance), dc, w) - at_formation)
