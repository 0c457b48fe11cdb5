"""A physical bridge (liquid volume, surface tension, contact angle): the d_c and dE it
implies, by Rabinovich et al.'s force in its published form and Lian et al.'s rupture
distance, and the MD law built on them."""

import math

import pytest
from scipy.integrate import quad
from wetmd.kernels.laws import bridge_force

from wetmd.cli import main
from wetmd.ed.model import EDModel
from wetmd.md.model import MDModel
from wetmd.scene import Scene

R = 0.5  # sphere radius [d]


def rabinovich_force(gap, volume, tension, angle):
    """Rabinovich et al. 2005, sphere-sphere, as published: 2 pi R gamma cos(theta) / (1 + D / (2 d_sp)),
    d_sp = (D / 2) (-1 + (1 + 2 V / (pi R D^2))^(1/2)) [energy / d]."""
    if gap == 0:
        return 2 * math.pi * R * tension * math.cos(angle)
    immersion = gap / 2 * (-1 + math.sqrt(1 + 2 * volume / (math.pi * R * gap**2)))
    return 2 * math.pi * R * tension * math.cos(angle) / (1 + gap / (2 * immersion))


def bridge_scene(volume=1e-3, tension=2.0, angle=20.0, **sections):
    return Scene.from_dict({"capillary": {"bridge_volume": volume, "surface_tension": tension,
                                          "contact_angle": angle}, **sections})


@pytest.mark.parametrize("volume, tension, angle", [(1e-3, 2.0, 20.0), (5e-4, 1.0, 0.0), (8e-3, 0.3, 60.0)])
def test_a_physical_bridge_sets_dc_by_lian_and_de_by_the_work_of_rabinovichs_force(volume, tension, angle):
    scene = bridge_scene(volume, tension, angle)
    theta = math.radians(angle)
    gap = (1 + theta / 2) * volume ** (1 / 3)  # Lian et al. 1993
    assert scene.rupture_distance == pytest.approx(1 + gap, rel=1e-14)
    work, _ = quad(rabinovich_force, 0.0, gap, args=(volume, tension, theta), epsabs=1e-14, epsrel=1e-12)
    assert scene.rupture_energy == pytest.approx(work, rel=1e-9)
    # both engines read them: the event-driven square well of the same bridge
    assert EDModel.of(scene).rupture_distance == scene.rupture_distance
    assert EDModel.of(scene).rupture_energy == scene.rupture_energy


def test_the_md_law_of_a_physical_bridge_is_rabinovichs_force_itself():
    """Normalised to dE from contact to d_c (every law is), the thin film's Rabinovich law
    is the published force with its own amplitude 2 pi R gamma cos(theta)."""
    volume, tension, angle = 1e-3, 2.0, 20.0
    model = MDModel.of(bridge_scene(volume, tension, angle, md={"force_law": "rabinovich"}))
    assert model.capillary_scale == pytest.approx(2 * math.pi * R * tension * math.cos(math.radians(angle)), rel=1e-12)
    for r in (1.0, 1.01, 1.05, model.rupture_distance - 1e-6):
        assert bridge_force(model, r) == pytest.approx(
            rabinovich_force(r - 1.0, volume, tension, math.radians(angle)), rel=1e-10)


def test_the_energies_of_a_physical_bridge_scene_follow_its_de():
    scene = bridge_scene()
    assert scene.t0 == pytest.approx(Scene.default().t0 / scene.rupture_energy, rel=1e-12)  # t0 ~ 1 / dE


@pytest.mark.parametrize("sections, message", [
    ({"capillary": {"bridge_volume": 1e-3}}, r"capillary\.bridge_volume = 0\.001 needs capillary\.surface_tension > 0"),
    ({"capillary": {"bridge_volume": 1e-3, "surface_tension": 1.0, "rupture_distance": 1.05}},
     r"capillary\.rupture_distance = 1\.05 with capillary\.bridge_volume = 0\.001: the bridge sets rupture_distance "
     r"\(1\.1\); leave rupture_distance out"),
    ({"capillary": {"bridge_volume": 1e-3, "surface_tension": 1.0, "rupture_energy": 2.0}},
     r"capillary\.rupture_energy = 2\.0 with capillary\.bridge_volume"),
    ({"capillary": {"bridge_volume": 2.0, "surface_tension": 1.0}},
     r"capillary\.bridge_volume = 2\.0: its rupture distance 2\.25992 d is outside 1 < rupture_distance <= 2"),
    ({"capillary": {"contact_angle": 90.0}}, r"capillary\.contact_angle = 90\.0: allowed is 0 <= contact_angle < 90"),
    ({"capillary": {"bridge_volume": -1.0}}, r"capillary\.bridge_volume = -1\.0: allowed is a finite liquid volume"),
])
def test_a_physical_bridge_refuses_what_contradicts_it(sections, message):
    with pytest.raises(ValueError, match=message):
        Scene.from_dict(sections)


def test_scene_resolved_prints_the_dc_and_de_a_bridge_implies(capsys):
    assert main(["scene", "--set", "capillary.bridge_volume=0.001", "--set", "capillary.surface_tension=2",
                 "--set", "capillary.contact_angle=20", "--set", "md.force_law=rabinovich", "--resolved"]) == 0
    out = capsys.readouterr().out
    scene = bridge_scene()
    assert f"# rupture_distance = {scene.rupture_distance:.6g}  (set by the physical bridge)" in out
    assert f"# rupture_energy = {scene.rupture_energy:.6g}  (set by the physical bridge)" in out
    assert f"rupture distance d_c [d] (the physical bridge's) = {scene.rupture_distance:.6g}" in out


def test_a_physical_bridge_gives_t0_in_de_and_says_it_is_far_from_the_papers_regime(capsys):
    """T0 = 45 in the unit gamma d^2 is 251 dE for this bridge: `scene --resolved` says so,
    and that a run to t0 costs about 251 / 45 times the paper's gas."""
    assert main(["scene", "--set", "capillary.bridge_volume=0.001", "--set", "capillary.surface_tension=2",
                 "--set", "capillary.contact_angle=20", "--resolved"]) == 0
    out = capsys.readouterr().out
    scene = bridge_scene()
    ratio = 45.0 / scene.rupture_energy
    assert 250 < ratio < 252
    assert f"#   T0 / dE = {ratio:.6g}" in out and "rupture energy dE [gamma d^2]" in out
    assert f"# note: T0 / dE = {ratio:.4g}, above 200" in out and f"{ratio / 45:.2g} times the paper's gas" in out
    assert scene.temperature_in_dE() == f"T0 = 45 gamma d^2 = {ratio:.4g} dE"
    main(["scene", "--resolved"])
    assert "note:" not in capsys.readouterr().out  # the paper's T0 = 45 dE
