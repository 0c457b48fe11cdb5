"""The MD model resolved from a scene: defaults, derived constants, what compiles, provenance."""

import math

import h5py
import pytest
from scipy.integrate import quad
from wetmd.kernels.bridge_laws import law as bridge_law
from wetmd.kernels.laws import bridge_force, bridge_potential

from wetmd.md.model import MDModel
from wetmd.scene import Scene


def test_default_dt_is_a_thirtieth_of_the_contact_time():
    scene = Scene.default()
    # k = 1.25e5: 2 % overlap at relative speed 10 (mu v^2 / 2 = k delta^2 / 2)
    assert math.sqrt(0.5 * 100 / scene["md"]["stiffness"]) == pytest.approx(0.02)
    model = MDModel.of(scene)
    assert model.contact_time == pytest.approx(math.pi * math.sqrt(0.5 / 1.25e5))
    assert model.dt == pytest.approx(model.contact_time / 30)
    assert MDModel.of(scene.replace(md={"dt": 1e-4})).dt == 1e-4


def test_default_shell_width_fits_any_rupture_distance():
    shell = {"force_law": "shell"}
    assert MDModel.of(Scene.from_dict({"md": shell})).shell_width == 0.02
    assert MDModel.of(Scene.default()).shell_width == 0.0  # the default law, the well: no shell
    assert MDModel.of(Scene.from_dict({"capillary": {"film": "thick"}, "md": shell})).shell_width == 0.01
    assert MDModel.of(Scene.from_dict({"capillary": {"film": "thick"}, "md": {"force_law": "constant"}})).shell_width \
        == 0.02
    narrow = MDModel.of(Scene.from_dict({"capillary": {"rupture_distance": 1.01, "film": "thick"},
                                         "md": {"thick_shell": "inside", **shell}}))
    assert narrow.shell_width == pytest.approx(0.005)
    assert narrow.formation_distance == pytest.approx(1.005)


@pytest.mark.parametrize("law", ["shell", "constant", "willett", "rabinovich"])
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_bridge_climbs_exactly_de_from_formation_to_rupture(law, film):
    scene = Scene.from_dict({"capillary": {"film": film, "rupture_energy": 1.7}, "md": {"force_law": law}})
    model = MDModel.of(scene)
    assert bridge_potential(model, model.formation_distance) == pytest.approx(0.0, abs=1e-14)
    assert bridge_potential(model, model.rupture_distance) == pytest.approx(1.7, rel=1e-12)
    # an independent route: the work of the force law's profile, integrated numerically
    # from formation to rupture (not the primitive `cumulative` the constants are built on)
    points = [model.rupture_distance - model.shell_width] if law == "shell" else None
    work, _ = quad(lambda r: bridge_force(model, r), model.formation_distance, model.rupture_distance,
                   points=points, epsabs=1e-13, epsrel=1e-12, limit=200)
    assert work == pytest.approx(1.7, rel=1e-9)


def test_features_hold_structure_only():
    """Runs that differ in N, phi, d_c, dE, stiffness, dt or shell width share compiled code."""
    base = Scene.default()
    variants = [
        base.replace(system={"n_particles": 8192}), base.replace(system={"volume_fraction": 0.05}),
        base.replace(capillary={"rupture_distance": 1.01}), base.replace(capillary={"rupture_energy": 2.0}),
        base.replace(md={"stiffness": 5000.0}), base.replace(md={"dt": 1e-4}), base.replace(md={"shell_width": 0.01}),
    ]
    assert {MDModel.of(v).features for v in variants} == {MDModel.of(base).features}
    assert MDModel.of(base.replace(capillary={"film": "thick"})).features == MDModel.of(base).features
    for other in (base.replace(md={"precision": "float32"}), base.replace(md={"force_law": "willett"}), base.replace(md={"core": "hertz"}),
                  base.replace(system={"boundaries": "periodic"}), base.replace(capillary={"rupture_energy": 0.0},
                                                                            run={"t_unit": "time"})):
        assert MDModel.of(other).features != MDModel.of(base).features


def test_a_second_scene_with_other_floats_compiles_nothing(tmp_path):
    """Kernels are built per feature set: two scenes that differ in every float get the
    very same kernel objects (no second module)."""
    from wetmd.kernels.md import build_kernels

    a = MDModel.of(Scene.default())
    b = MDModel.of(Scene.default().replace(system={"n_particles": 3000}, capillary={"rupture_distance": 1.035},
                                           md={"stiffness": 2e4, "shell_width": 0.01}))
    assert build_kernels(a.features) is build_kernels(b.features)
    assert build_kernels(a.features).forces.module is build_kernels(b.features).forces.module


def test_run_file_records_the_model_whole(tmp_path):
    from wetmd.io.h5md import RunFile
    from wetmd.runner import run_to_file

    scene = Scene.from_dict({"system": {"n_particles": 50}, "run": {"t_end": 0.01, "sample_interval": 0.01},
                             "capillary": {"film": "thick"}, "md": {"force_law": "shell"}})
    path = tmp_path / "run.h5md"
    run_to_file(scene, "md", path)
    with RunFile(path) as run:
        assert MDModel.from_metadata(run.metadata) == MDModel.of(scene)
    with h5py.File(path) as f:
        assert f["parameters/wetmd"].attrs["md_model.shell_width"] == 0.01
        assert f["parameters/wetmd"].attrs["md_model.formation_distance"] == 1.07  # the shell outside d_c
        assert f["parameters/wetmd"].attrs["md_model.rupture_distance"] == pytest.approx(1.08)


def test_thick_shell_outside_forms_at_dc_and_ruptures_at_dc_plus_w():
    scene = Scene.from_dict({"capillary": {"film": "thick"}, "md": {"thick_shell": "outside", "force_law": "shell"}})
    model = MDModel.of(scene)
    assert model.formation_distance == 1.07 and model.rupture_distance == pytest.approx(1.08)
    assert model.list_radius == pytest.approx(1.08 + 0.3)
    assert bridge_potential(model, 1.07) == pytest.approx(0.0, abs=1e-14)
    assert bridge_potential(model, 1.08) == pytest.approx(1.0, rel=1e-12)
    assert model.features == MDModel.of(scene.replace(md={"thick_shell": "inside"})).features  # a launch value
    inside = MDModel.of(scene.replace(md={"thick_shell": "inside"}))
    assert inside.formation_distance == pytest.approx(1.06) and inside.rupture_distance == 1.07
    thin = MDModel.of(Scene.from_dict({"md": {"thick_shell": "outside", "thin_shell": "inside", "force_law": "shell"}}))
    assert thin.formation_distance == 1.0 and thin.rupture_distance == 1.07  # the thin film ignores it
    jump = MDModel.of(Scene.from_dict({"capillary": {"film": "thick"}, "md": {"force_law": "constant"}}))
    assert jump.formation_distance == pytest.approx(1.05) and jump.rupture_distance == 1.07  # inside, always
    assert Scene.default()["md"]["thick_shell"] == "outside"  # the default (validation/md_defaults)


def test_adaptive_stiffness_levels_follow_the_temperature_down_to_the_floor():
    """k = k_scene * max(T, floor dE) / T0 rounded down to a power of 2 (T0 = 45: T = 20
    asks for k/2, T = 0.1 for k/32 since the floor is dE); a level moves back only when T
    has left it by more than a factor 2; off, or dry, it stays 0."""
    scene = Scene.from_dict({"md": {"adaptive_stiffness": True, "force_law": "well"}})  # no bump limit
    model = MDModel.of(scene)
    assert [model.stiffness_level(t) for t in (45.0, 30.0, 20.0, 5.0, 1.5, 0.1)] == [0, 0, 1, 3, 4, 5]
    soft = model.at_level(3)
    assert soft.stiffness == model.stiffness / 8 and soft.dt == pytest.approx(model.dt * 8**0.5, rel=1e-15)
    assert soft.contact_time == pytest.approx(model.contact_time * 8**0.5, rel=1e-15)
    assert soft.contact_time / soft.dt == pytest.approx(model.contact_time / model.dt, rel=1e-15)
    assert [soft.stiffness_level(t) for t in (45 / 2**3.5, 45 / 2**2.5, 45 / 2**1.5, 45 / 2**4.5)] == [3, 3, 1, 4]
    floor = MDModel.of(scene.replace(md={"adaptive_floor": 5.0}))
    assert floor.stiffness_level(0.1) == 3  # T_eff = 5 dE
    assert MDModel.of(Scene.from_dict({"md": {"adaptive_stiffness": False}})).stiffness_level(0.1) == 0
    assert Scene.default()["md"]["adaptive_stiffness"]  # the default (validation/clustered, validation/md_defaults)
    dry = Scene.from_dict({"capillary": {"rupture_energy": 0.0}, "run": {"t_unit": "time"},
                           "md": {"adaptive_stiffness": True}})
    assert MDModel.of(dry).stiffness_level(0.1) == 0


def test_adaptive_stiffness_keeps_a_narrow_shell_resolved():
    """At d_c = 1.01 the shell is w = 0.005: a pair escaping at (2 dE / mu)^(1/2) = 2
    crosses it in w / (2 dt) = 11.9 steps at the scene's dt, so the rule stops at level 1
    (8.4 steps; level 2 would give 6.0) however cold the gas; the thin film's default
    w = 0.02 (47.7 steps) allows level 5 (8.4 steps), the floor's, and the thick film's
    w = 0.01 (23.9 steps) level 3: all at dt = t_c / 30. At the shell law's default step,
    t_c / 120 (w / (16 x 10) at d_c = 1.01: the bump crossed in 16 steps at the impact speed
    10), each crosses its shell in four times the steps or more, and the rule reaches the
    floor's level 5 in all three."""
    from wetmd.md.model import MIN_SHELL_STEPS

    t_c = MDModel.of(Scene.default()).contact_time
    for film, dc, dt in (("thin", 1.01, 0.005 / 160), ("thin", 1.07, t_c / 120), ("thick", 1.07, t_c / 120)):
        own = MDModel.of(Scene.from_dict({"capillary": {"rupture_distance": dc, "film": film},
                                          "md": {"force_law": "shell"}}))
        assert own.dt == pytest.approx(dt) and own.stiffness_level(0.1) == 5
    shell = {"adaptive_stiffness": True, "force_law": "shell", "dt": t_c / 30}
    narrow = MDModel.of(Scene.from_dict({"capillary": {"rupture_distance": 1.01}, "md": shell}))
    steps = narrow.shell_width / (2.0 * narrow.dt)
    assert steps == pytest.approx(11.94, abs=0.01) and MIN_SHELL_STEPS == 8
    assert narrow.law_level_limit() == 1 and narrow.stiffness_level(0.1) == 1
    assert steps / 2**0.5 >= MIN_SHELL_STEPS > steps / 2**1
    assert narrow.at_level(2).law_level_limit() == 1  # the same limit from any level
    default = MDModel.of(Scene.from_dict({"md": shell}))
    assert default.law_level_limit() == 5 and default.stiffness_level(0.1) == 5
    thick = MDModel.of(Scene.from_dict({"capillary": {"film": "thick"}, "md": shell}))
    assert thick.law_level_limit() == 3 and thick.stiffness_level(0.1) == 3
    well = MDModel.of(Scene.from_dict({"capillary": {"rupture_distance": 1.01}, "md": {"force_law": "well"}}))
    assert well.stiffness_level(0.1) == 5  # no bump: the floor's level
    willett = MDModel.of(Scene.from_dict({"capillary": {"rupture_distance": 1.07},
                                          "md": {"adaptive_stiffness": True, "force_law": "willett"}}))
    assert willett.stiffness_level(0.1) == 5  # its pull at contact presses nothing (it stops at contact)


def test_thin_shell_outside_keeps_every_bridge_within_dc_in_the_flat_part():
    inside = MDModel.of(Scene.from_dict({"md": {"thin_shell": "inside", "force_law": "shell"}}))
    outside = MDModel.of(Scene.from_dict({"md": {"force_law": "shell"}}))
    assert Scene.default()["md"]["thin_shell"] == "outside"  # the default (validation/md_defaults)
    assert inside.rupture_distance == 1.07 and outside.rupture_distance == pytest.approx(1.09)
    assert outside.formation_distance == inside.formation_distance == 1.0 and outside.shell_width == 0.02
    assert bridge_potential(outside, 1.07) == pytest.approx(0.0, abs=1e-14)  # the well's bottom up to d_c
    assert bridge_potential(inside, 1.06) == pytest.approx(0.5, rel=1e-12)  # half-way up the inside shell
    assert bridge_potential(outside, 1.09) == pytest.approx(1.0, rel=1e-12)
    assert outside.features == inside.features


def test_half_list_on_the_cpu_full_on_cuda():
    assert MDModel.of(Scene.default()).features[-1] == "half"
    assert MDModel.of(Scene.from_dict({"md": {"device": "cuda"}})).features[-1] == "full"
    assert MDModel.of(Scene.from_dict({"md": {"neighbor_list": "full"}})).features[-1] == "full"
    with pytest.raises(ValueError, match=r"md.neighbor_list = 'half' with md.device = 'cuda'"):
        MDModel.of(Scene.from_dict({"md": {"neighbor_list": "half", "device": "cuda"}}))


def test_more_particles_than_a_list_slot_can_name_is_refused():
    from wetmd.kernels.geometry import MAX_PARTICLES

    scene = Scene.from_dict({"system": {"n_particles": MAX_PARTICLES + 1}})
    with pytest.raises(ValueError, match=r"system.n_particles = 67108865: the MD engine holds at most 67108864"):
        MDModel.of(scene)
    assert MDModel.of(scene.replace(system={"n_particles": MAX_PARTICLES})).length == scene.replace(
        system={"n_particles": MAX_PARTICLES}).box_length


def test_an_unknown_force_law_is_an_error_naming_the_laws_not_willett():
    """The laws' reference functions and the kernel generator refuse a name they do not know
    (an `else` once made every unknown name Willett's)."""
    from wetmd.kernels.bridge_laws import LAWS
    from wetmd.kernels.features import Features
    from wetmd.kernels.laws import profile
    from wetmd.kernels.md import build_kernels

    with pytest.raises(ValueError, match=r"md\.force_law = 'lj': allowed are 'well', 'shell', 'constant', 'willett', 'rabinovich'"):
        profile("lj", 1.03, 1.07, 0.02)
    with pytest.raises(ValueError, match=r"md\.force_law = 'lj'"):
        build_kernels(Features("float64", False, True, "lj", "linear", "half"))
    assert Scene.default()["md"]["force_law"] == LAWS[0]


@pytest.mark.parametrize("law, dc, film, length, level", [
    ("constant", 1.01, "thick", 0.005, 1), ("constant", 1.035, "thick", 0.0175, 4), ("willett", 1.01, "thick", None, 5),
    ("rabinovich", 1.01, "thick", None, 5), ("shell", 1.01, "thin", 0.005, 5), ("well", 1.01, "thin", None, 5),
    ("constant", 1.01, "thin", 0.01, 3), ("willett", 1.01, "thin", None, 5), ("willett", 1.035, "thin", None, 5),
    ("rabinovich", 1.07, "thin", None, 5)])
def test_adaptive_stiffness_keeps_every_laws_steepest_part_resolved(law, dc, film, length, level):
    """Each law's steepest part (`steep_length`: the constant law's r_r - r_f, Willett's
    lambda, Rabinovich's a, the shell's w) is crossed in at least MIN_SHELL_STEPS steps at
    the escape speed 2 at every level the rule allows: the constant law's thick film at
    d_c = 1.01 pulls over 0.005 d and stays at level 1 (at level 5 its gas heated by 6 %
    of its kinetic energy within 0.25 t0: the drift check stopped it); the well law has
    none to resolve."""
    from wetmd.md.model import MIN_SHELL_STEPS

    model = MDModel.of(Scene.from_dict({"capillary": {"rupture_distance": dc, "film": film},
                                        "md": {"force_law": law}}))
    steep = bridge_law(law).steep_length(model.rupture_distance, model.formation_distance, model.shell_width,
                                         model.contact_angle)
    if length is not None:
        assert steep == pytest.approx(length)
    assert model.stiffness_level(0.1) == level
    if steep is not None:
        crossing = steep / (2.0 * model.at_level(level).dt)
        assert crossing >= MIN_SHELL_STEPS and (level == 5 or crossing / 2**0.5 < MIN_SHELL_STEPS)
