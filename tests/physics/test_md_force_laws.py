"""The Warp force kernel against the plain-Python laws (`wetmd.kernels.laws`).

Two particles at distance r, bridged or not: the force and potential energy the
engine computes must be those of the core law plus U_b(r) and F = -dU/dr, for every
force law, film model and core law, at r from deep core overlap to beyond d_c.
"""

import numpy as np
import pytest
from helpers import few_body_scene, pair_state
from wetmd.kernels.laws import bridge_force, bridge_potential

from wetmd.md import MDEngine
from wetmd.md.model import MDModel


def core(model, r):
    """(U, -dU/dr) of the core law [dE, dE/d]."""
    delta = max(1.0 - r, 0.0)
    if model.core == "hertz":
        return 0.4 * model.stiffness * delta**2.5, model.stiffness * delta**1.5
    return 0.5 * model.stiffness * delta**2, model.stiffness * delta


def kernel_pair(scene, r, bridged):
    """(U, force on the right particle along +x) from the engine's first force evaluation."""
    engine = MDEngine(scene, pair_state(scene, gap=r, speed=0.0, bridged=bridged), level=0)
    forces = engine.forces()
    assert forces[0, 0] == -forces[1, 0] and not forces[:, 1:].any()  # opposite, along the line
    return engine.observables()["potential_energy"], float(forces[1, 0])


@pytest.mark.parametrize("core_law", ["linear", "hertz"])
@pytest.mark.parametrize("film", ["thin", "thick"])
@pytest.mark.parametrize("law", ["shell", "constant", "willett", "rabinovich"])
def test_kernel_force_and_energy_match_the_laws(law, film, core_law):
    # a contact angle of 30 degrees: the Rabinovich law's shape depends on it (the others ignore it)
    scene = few_body_scene(film=film, md={"force_law": law, "core": core_law}, capillary={"contact_angle": 30.0})
    model = MDModel.of(scene)
    dc = model.rupture_distance
    distances = np.concatenate([np.linspace(0.93, 0.999, 7), np.linspace(1.0, dc - 1e-4, 25),
                                [dc - 0.3 * model.shell_width, dc + 1e-3, dc + 0.05]])
    for r in distances:
        u_core, f_core = core(model, r)
        bridged = r < dc
        u, f = kernel_pair(scene, r, bridged)
        expected_u = u_core + (bridge_potential(model, r) if bridged else 0.0)
        expected_f = f_core - (bridge_force(model, r) if bridged else 0.0)
        assert u == pytest.approx(expected_u, rel=1e-10, abs=1e-11), (r, u, expected_u)
        assert f == pytest.approx(expected_f, rel=1e-10, abs=1e-9), (r, f, expected_f)
    # F = -dU/dr of the reference itself, central differences (where U is smooth)
    smooth = np.linspace(0.97, dc - 2e-3, 60)
    smooth = smooth[np.abs(smooth - model.formation_distance) > 1e-3]  # U_b has a kink where a thick-film force starts
    for r in smooth:
        h = 1e-7
        slope = (bridge_potential(model, r + h) - bridge_potential(model, r - h)) / (2 * h)
        assert slope == pytest.approx(bridge_force(model, r), rel=1e-5, abs=1e-4), r


def test_unbridged_pair_feels_only_its_core():
    scene = few_body_scene(film="thin", md={"force_law": "constant"})
    for r in (1.02, 1.06):  # inside d_c, but never bridged: no attraction
        assert kernel_pair(scene, r, bridged=False) == (0.0, 0.0)
    assert bridge_force(MDModel.of(scene), 1.02) > 0  # the same pair bridged is pulled


@pytest.mark.parametrize("law", ["constant", "willett", "rabinovich"])
def test_the_bridge_stops_pulling_when_the_cores_touch(law):
    """The thin-film laws whose force is largest at contact pull nothing while the cores
    overlap: the engine's pair 0.005 d deep feels its core alone and holds the core's
    energy alone (U_b = U_b(d) = 0), so a bonded pair at rest sits at contact, not pressed
    into a well F_c^2 / 2k below it (a pull held below d made one 0.2-3.6 dE deep)."""
    scene = few_body_scene(film="thin", md={"force_law": law})
    model = MDModel.of(scene)
    assert bridge_force(model, 1.0) > 14.0  # the jump at contact [dE/d] at d_c = 1.07: dE / (d_c - d) = 14.3 (constant), 55 (Willett)
    for r in (0.995, 0.95):
        assert bridge_force(model, r) == 0.0 == bridge_potential(model, r)
    u, f = kernel_pair(scene, 0.995, bridged=True)
    assert u == pytest.approx(0.5 * model.stiffness * 0.005**2, rel=1e-9)
    assert f == pytest.approx(model.stiffness * 0.005, rel=1e-9)
