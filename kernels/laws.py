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

    U_b(r) = dE (Phi(clamp(r, r_f, d_c)) - Phi(r_f)) / (Phi(d_c) - Phi(r_f)) + F_d min(r - d, 0),

so U_b = 0 where the bridge forms (no jump in energy), U_b = dE from d_c on, and a
pair climbs exactly dE between formation and rupture; at rupture that dE leaves
as dissipated energy. The attractive force on each particle is
dU_b/dr = dE f(r) / (Phi(d_c) - Phi(r_f)) on [r_f, d_c), zero elsewhere, except that
while the cores overlap (r < d) it is held at its contact value F_d (the force at
r = d: non-zero only for the thin film, whose r_f is d). Switching it off there made
the constant and Willett laws jump from their largest force to none at r = d, and a
bound dimer's energy wander by a third of dE. (A thick film cannot let the
attraction reach below r_f: a fixed potential would then take less than dE between
formation and rupture.)

  * well:     no force at all (f = 0): the event-driven square well, applied as an
              impulse inside the step. A bridged pair whose centres reach d_c outward
              during the coming drift ruptures if its normal kinetic energy at d_c
              exceeds dE, leaving with exactly dE less of it; otherwise it is reflected
              elastically at d_c. The events are found and applied one after another
              between the first half kick and the drift, which ends where the
              event-driven flight does (`wetmd.kernels.forces.well_kernels`). No shell, no
              width, no tangential help: only the radial energy at d_c decides, as in the
              event-driven model;
  * shell:    f = sin^2(pi x), x = (r - d_c + w) / w in [0, 1]: a smooth bump in the
              shell [d_c - w, d_c], with d_c here the MD's rupture distance (the scene's
              d_c + w by default: the shell outside the square well's d_c, `MDModel`);
              continuous force: bound pairs conserve energy; the square well as w -> 0;
  * constant: f = 1 (a force dE / (d_c - r_f): dE / (d_c - d) for the thin film,
              dE / w in the shell for the thick film);
  * willett:  f = 1 / (1 + 1.05 S + 2.5 S^2), S = (r - d) / lambda, the shape of
              Willett et al., Langmuir 16, 9396 (2000) for equal spheres of radius R,
              with lambda = sqrt(V / R) and the bridge volume V from the rupture
              criterion d_c - d = V^(1/3) (Lian et al. 1993, zero contact angle).
"""

from __future__ import annotations

import math

from ..units import DIAMETER, REDUCED_MASS

WILLETT_A = 1.05
WILLETT_B = 2.5
WILLETT_Q = math.sqrt(4.0 * WILLETT_B - WILLETT_A**2)


LAWS = ("shell", "well", "constant", "willett")
"""The bridge force laws, the default first (`wetmd.scene.FORCE_LAWS` reads them here)."""


def _unknown(law: str) -> ValueError:
    return ValueError(f"md.force_law = {law!r}: allowed are {', '.join(map(repr, LAWS))}")


def willett_length(rupture_distance: float) -> float:
    """Willett's length lambda = sqrt(V / R) [d] with V = (d_c - d)^3 and R = d / 2."""
    return math.sqrt((rupture_distance - DIAMETER) ** 3 / (DIAMETER / 2.0))


def profile(law: str, r: float, rupture_distance: float, shell_width: float) -> float:
    """The dimensionless force profile f(r) of `law` on [d, d_c] (0 outside)."""
    if law == "well" or not DIAMETER <= r <= rupture_distance:
        return 0.0
    if law == "shell":
        x = (r - rupture_distance + shell_width) / shell_width
        return math.sin(math.pi * x) ** 2 if x > 0 else 0.0
    if law == "constant":
        return 1.0
    if law != "willett":
        raise _unknown(law)
    s = (r - DIAMETER) / willett_length(rupture_distance)
    return 1.0 / (1.0 + WILLETT_A * s + WILLETT_B * s * s)


def cumulative(law: str, r: float, rupture_distance: float, shell_width: float) -> float:
    """Phi(r) = integral of f from d to r [d], in closed form."""
    if law == "well":
        return 0.0
    r = min(max(r, DIAMETER), rupture_distance)
    if law == "shell":
        x = max((r - rupture_distance + shell_width) / shell_width, 0.0)
        return shell_width * (x / 2.0 - math.sin(2.0 * math.pi * x) / (4.0 * math.pi))
    if law == "constant":
        return r - DIAMETER
    if law != "willett":
        raise _unknown(law)
    lam = willett_length(rupture_distance)
    s = (r - DIAMETER) / lam
    return lam * 2.0 / WILLETT_Q * (
        math.atan((2.0 * WILLETT_B * s + WILLETT_A) / WILLETT_Q) - math.atan(WILLETT_A / WILLETT_Q)
    )


def bridge_constants(law: str, rupture_distance: float, shell_width: float, formation_distance: float,
                     rupture_energy: float) -> tuple[float, float]:
    """(Phi(r_f), dE / (Phi(d_c) - Phi(r_f))) of `law` for a bridge formed at `formation_distance`;
    (0, 0) for the well, whose dE is taken by the impulse at d_c, not by a force."""
    if law == "well":
        return 0.0, 0.0
    at_formation = cumulative(law, formation_distance, rupture_distance, shell_width)
    return at_formation, rupture_energy / (cumulative(law, rupture_distance, rupture_distance, shell_width)
                                           - at_formation)


def bridge_force(model, r: float) -> float:
    """dU_b/dr [energy / length] of a bridged pair of the `wetmd.md.model.MDModel` at `r`: the
    attraction on [r_f, d_c), held at its contact value below d, 0 elsewhere. Reference for the tests."""
    r = max(r, DIAMETER)
    if not model.formation_distance <= r < model.rupture_distance:
        return 0.0
    return model.capillary_scale * profile(model.force_law, r, model.rupture_distance, model.shell_width)


def bridge_potential(model, r: float) -> float:
    """U_b(r) [energy] of a bridged pair of the `wetmd.md.model.MDModel` (reference for the tests)."""
    law, dc, w, rf = model.force_law, model.rupture_distance, model.shell_width, model.formation_distance
    inside = model.contact_force * min(r - DIAMETER, 0.0)
    return model.capillary_scale * (cumulative(law, max(r, rf), dc, w) - model.phi_formation) + inside


def contact_time(stiffness: float, core: str) -> float:
    """Duration [tau] of an elastic core collision at relative speed 10: pi (mu / k)^(1/2) for the
    linear core; 3.2145 (mu^2 / (k^2 v))^(1/5) for Hertz (Landau & Lifshitz), mu = m / 2."""
    mu = REDUCED_MASS
    if core == "linear":
        return math.pi * math.sqrt(mu / stiffness)
    return 3.2145 * (mu**2 / (stiffness**2 * 10.0)) ** 0.2


def default_shell_width(film: str, law: str, rupture_distance: float) -> float:
    """The shell width w [d] when `md.shell_width` is not given: min(w0, (d_c - d) / 2), w0 = 0.01
    for the thick film with the shell law, else 0.02. With the shell inside d_c, thick-film
    bridges formed at d_c - w, a t0 bias that w = 0.02 made +3.5 % and w = 0.01 +1.5 %
    (validation/work_precision); with the shell outside d_c (the default) 0.01 still beats
    0.02 (validation/md_defaults); the laws with force jumps (dE / w in the shell) lose more
    than they gain from a narrow shell."""
    widest = 0.01 if film == "thick" and law == "shell" else 0.02
    return min(widest, (rupture_distance - DIAMETER) / 2.0)
