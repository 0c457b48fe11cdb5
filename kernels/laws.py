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
dU_b/dr = dE f(r) / (Phi(d_c) - Phi(r_f)) on [r_f, d_c) and zero elsewhere, the cores'
overlap (r < d) included: a thin-film bridge that pulls at contact (F_c = dE f(d) /
(Phi(d_c) - Phi(r_f)), the constant, Willett and Rabinovich laws) stops pulling when the
cores touch, a force jump that the step pays like the others (`wetmd.kernels.forces`,
`jump_work`). A pull held below d would press the soft cores into each other at rest,
by F_c / k, into a well F_c^2 / 2k deep that hard grains do not have (0.2 to 3.6 dE
per bond at the adaptive core's stiffnesses): the clustered gas took that energy as
heat and ruptures.

The laws themselves, one module each (their profiles f, cumulative works Phi, Warp
functions and what they need), are in `wetmd.kernels.bridge_laws`, whose registry every
other place reads.
"""

from __future__ import annotations

import math

from ..units import DIAMETER, REDUCED_MASS
from .bridge_laws import EVENTS
from .bridge_laws import law as bridge_law


def profile(law: str, r: float, rupture_distance: float, shell_width: float, contact_angle: float = 0.0) -> float:
    """The dimensionless force profile f(r) of `law` on [d, d_c] (0 outside); the contact
    angle [rad] shapes the Rabinovich law only."""
    module = bridge_law(law)
    if not DIAMETER <= r <= rupture_distance:
        return 0.0
    return module.profile(r, rupture_distance, shell_width, contact_angle)


def cumulative(law: str, r: float, rupture_distance: float, shell_width: float, contact_angle: float = 0.0) -> float:
    """Phi(r) = integral of f from d to r [d], in closed form (r clamped to [d, d_c])."""
    module = bridge_law(law)
    return module.cumulative(min(max(r, DIAMETER), rupture_distance), rupture_distance, shell_width, contact_angle)


def bridge_constants(law: str, rupture_distance: float, shell_width: float, formation_distance: float,
                     rupture_energy: float, contact_angle: float = 0.0) -> tuple[float, float]:
    """(Phi(r_f), dE / (Phi(d_c) - Phi(r_f))) of `law` for a bridge formed at `formation_distance`;
    (0, 0) for a law of events at d_c, whose dE is taken by the impulse there, not by a force."""
    if bridge_law(law).KIND == EVENTS:
        return 0.0, 0.0
    at_formation = cumulative(law, formation_distance, rupture_distance, shell_width, contact_angle)
    return at_formation, rupture_energy / (cumulative(law, rupture_distance, rupture_distance, shell_width,
                                                      contact_angle) - at_formation)


def bridge_force(model, r: float) -> float:
    """dU_b/dr [energy / length] of a bridged pair of the `wetmd.md.model.MDModel` at `r`: the
    attraction on [r_f, d_c), 0 elsewhere (the cores' overlap included). Reference for the tests."""
    if not model.formation_distance <= r < model.rupture_distance:
        return 0.0
    return model.capillary_scale * profile(model.force_law, r, model.rupture_distance, model.shell_width,
                                           model.contact_angle)


def bridge_potential(model, r: float) -> float:
    """U_b(r) [energy] of a bridged pair of the `wetmd.md.model.MDModel` (reference for the tests)."""
    law, dc, w, rf = model.force_law, model.rupture_distance, model.shell_width, model.formation_distance
    return model.capillary_scale * (cumulative(law, max(r, rf), dc, w, model.contact_angle) - model.phi_formation)


def contact_time(stiffness: float, core: str) -> float:
    """Duration [tau] of an elastic core collision at relative speed 10: pi (mu / k)^(1/2) for the
    linear core; 3.2145 (mu^2 / (k^2 v))^(1/5) for Hertz (Landau & Lifshitz), mu = m / 2."""
    mu = REDUCED_MASS
    if core == "linear":
        return math.pi * math.sqrt(mu / stiffness)
    return 3.2145 * (mu**2 / (stiffness**2 * 10.0)) ** 0.2


def default_shell_width(film: str, law: str, rupture_distance: float) -> float:
    """The shell width w [d] when `md.shell_width` is not given: the law's
    `DEFAULT_SHELL_WIDTH` for the film, at most (d_c - d) / 2."""
    return min(bridge_law(law).DEFAULT_SHELL_WIDTH[film], (rupture_distance - DIAMETER) / 2.0)
