"""Scene: defaults, derived quantities, overrides and every validation error."""

import math

import pytest

from wetmd.scene import SCHEMA, Scene


def test_defaults_are_the_papers():
    scene = Scene.default()
    assert scene["capillary"]["rupture_distance"] == 1.07
    assert scene["system"]["volume_fraction"] == 0.0195
    assert scene["system"]["temperature"] == 45.0
    assert scene.rupture_energy == 1.0


def test_derived_quantities_match_model_md():
    # docs/model.md: phi = 1.95 %, T0 = 45: n = 0.03724, g = 1.0505, t0 = 145.1 (thin), 126.7 (thick)
    scene = Scene.default()
    assert scene.number_density == pytest.approx(0.03724, abs=5e-6)
    assert scene.contact_value == pytest.approx(1.0505, abs=5e-5)
    assert scene.t0 == pytest.approx(145.1, abs=0.05)
    thick = scene.replace(capillary={"film": "thick"})
    assert thick.t0 == pytest.approx(126.7, abs=0.05)
    n = scene.n_particles
    assert math.pi * n / (6 * scene.box_length**3) == pytest.approx(0.0195, rel=1e-12)


def test_time_units_and_samples():
    scene = Scene.from_dict({"run": {"t_end": 1.0, "sample_interval": 0.25, "snapshots": 3}})
    assert scene.t_end == pytest.approx(scene.t0)
    assert len(scene.sample_times()) == 5
    assert scene.snapshot_times() == [scene.sample_times()[k] for k in (0, 2, 4)]
    plain = Scene.from_dict({"run": {"t_unit": "time", "t_end": 10.0, "sample_interval": 1.0}})
    assert plain.t_end == 10.0


def test_toml_round_trip():
    scene = Scene.from_dict({"system": {"n_particles": 123}, "md": {"dt": 1e-4}, "capillary": {"film": "thick"}})
    assert Scene.from_toml(scene.to_toml()) == scene


def test_overrides():
    scene = Scene.default().with_overrides(["system.n_particles=8192", "capillary.film=thick", "md.dt=1e-4"])
    assert scene.n_particles == 8192 and scene["capillary"]["film"] == "thick" and scene["md"]["dt"] == 1e-4
    with pytest.raises(ValueError, match=r"--set 'system\.nope=1': unknown key 'system\.nope'"):
        Scene.default().with_overrides(["system.nope=1"])
    with pytest.raises(ValueError, match=r"expected section\.key=value"):
        Scene.default().with_overrides(["n_particles"])


BAD_VALUES = [
    ({"system": {"n_particles": 1}}, r"system\.n_particles = 1: allowed is an integer 2 <= n_particles < 2\*\*31"),
    ({"system": {"n_particles": 2.5}}, r"system\.n_particles = 2\.5: expected int"),
    ({"system": {"n_particles": True}}, r"system\.n_particles = True: expected int"),
    ({"system": {"volume_fraction": 0.0}}, r"system\.volume_fraction = 0\.0: allowed is 0 < volume_fraction"),
    ({"system": {"volume_fraction": 0.7}}, r"system\.volume_fraction = 0\.7: allowed is .*close packing"),
    ({"system": {"temperature": -1.0}}, r"system\.temperature = -1\.0: allowed is a finite temperature > 0"),
    ({"system": {"temperature": float("nan")}}, r"system\.temperature = nan"),
    ({"system": {"boundaries": "box"}}, r"system\.boundaries = 'box': allowed values are 'walls-z', 'periodic'"),
    ({"system": {"seed": -3}}, r"system\.seed = -3"),
    ({"capillary": {"film": "wet"}}, r"capillary\.film = 'wet': allowed values are 'thin', 'thick'"),
    ({"capillary": {"rupture_distance": 1.0}}, r"capillary\.rupture_distance = 1\.0: allowed is 1 < rupture_distance"),
    ({"capillary": {"rupture_energy": -1.0}}, r"capillary\.rupture_energy = -1\.0"),
    ({"capillary": {"bridge_volume": float("inf")}}, r"capillary\.bridge_volume = inf: allowed is a finite liquid"),
    ({"capillary": {"surface_tension": -1.0}}, r"capillary\.surface_tension = -1\.0: allowed is a finite surface"),
    ({"capillary": {"contact_angle": -5.0}}, r"capillary\.contact_angle = -5\.0: allowed is 0 <= contact_angle < 90"),
    ({"contact": {"restitution": 1.5}}, r"contact\.restitution = 1\.5: allowed is 0 < restitution <= 1"),
    ({"run": {"t_end": 0.0}}, r"run\.t_end = 0\.0"),
    ({"run": {"t_unit": "s"}}, r"run\.t_unit = 's'"),
    ({"run": {"snapshots": -1}}, r"run\.snapshots = -1"),
    ({"run": {"checkpoint_every": -1}}, r"run\.checkpoint_every = -1: allowed is an integer >= 0"),
    ({"run": {"t_end": 1.0, "sample_interval": 2.0}}, r"run\.sample_interval = 2\.0: must be at most run\.t_end"),
    ({"md": {"force_law": "lj"}}, r"md\.force_law = 'lj': allowed values are 'well', 'shell', 'constant', 'willett', 'rabinovich'"),
    ({"md": {"core": "soft"}}, r"md\.core = 'soft'"),
    ({"md": {"stiffness": 0.0}}, r"md\.stiffness = 0\.0"),
    ({"md": {"shell_width": 0.1}}, r"md\.shell_width = 0\.1: must be below rupture_distance - 1 = 0\.07"),
    ({"md": {"dt": 0.01}}, r"md\.dt = 0\.01: too large for the contact time"),
    ({"md": {"precision": "float16"}}, r"md\.precision = 'float16'"),
    ({"md": {"device": "tpu"}}, r"md\.device = 'tpu'"),
    ({"md": {"max_bridges": 0}}, r"md\.max_bridges = 0"),
    ({"md": {"max_overlap": 1.0}}, r"md\.max_overlap = 1\.0"),
    ({"md": {"spatial_sort": 1}}, r"md\.spatial_sort = 1: expected bool"),
    ({"md": {"thick_shell": "middle"}}, r"md\.thick_shell = 'middle': allowed values are 'outside', 'inside'"),
    ({"md": {"neighbor_list": "quarter"}}, r"md\.neighbor_list = 'quarter': allowed values are 'auto', 'half', 'full'"),
    ({"md": {"thin_shell": "middle"}}, r"md\.thin_shell = 'middle': allowed values are 'outside', 'inside'"),
    ({"ed": {"cell_size": 0.5}}, r"ed\.cell_size = 0\.5: allowed is rupture_distance = 1\.07 <= cell_size"),
    ({"system": {"n_particles": 2, "volume_fraction": 0.15}}, r"system\.n_particles = 2: box length .* too small"),
    ({"capillary": {"rupture_energy": 0.0}}, r"run\.t_unit = 't0' with capillary\.rupture_energy = 0"),
    ({"md": {"adaptive_stiffness": "yes"}}, r"md\.adaptive_stiffness = 'yes': expected bool"),
    ({"md": {"adaptive_floor": 0.0}}, r"md\.adaptive_floor = 0\.0: allowed is a temperature > 0 \[dE\]"),
    ({"md": {"drift_tolerance": -0.1}}, r"md\.drift_tolerance = -0\.1: allowed is a tolerance > 0 on the balance"),
    ({"systems": {}}, r"unknown scene section\(s\) \['systems'\]"),
    ({"system": {"particles": 3}}, r"unknown key\(s\) \['system\.particles'\]"),
    ({"system": 3}, r"\[system\] must be a table"),
]


@pytest.mark.parametrize("data, message", BAD_VALUES)
def test_bad_values_name_key_value_and_allowed(data, message):
    """Refused where the scene is read, or where an engine resolves it (its own keys:
    `wetmd.md.model.check`, `wetmd.ed.model.EDModel.of`), before any run starts."""
    from wetmd.runner import model_class
    from wetmd.scene import ENGINES

    with pytest.raises(ValueError, match=message):
        scene = Scene.from_dict(data)
        for engine in ENGINES:
            model_class(engine).of(scene)


def test_every_key_has_a_bad_value_test():
    tested = {f"{s}.{k}" for data, _ in BAD_VALUES for s, keys in data.items() if isinstance(keys, dict) for k in keys}
    untested = {f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys} - tested
    assert untested == {"md.skin", "md.max_neighbors", "md.energy_tolerance"}  # same checks as tested keys


def test_malformed_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[system\nn_particles = 3")
    with pytest.raises(ValueError, match=r"bad\.toml: scene is not valid TOML"):
        Scene.load(path)
    with pytest.raises(ValueError, match=r"cannot read scene file"):
        Scene.load(tmp_path / "missing.toml")


def test_read_by_leaves_out_the_section_only_the_other_engine_reads():
    scene = Scene.default()
    assert "md" not in scene.read_by("ed") and scene.read_by("ed")["ed"] == scene.to_dict()["ed"]
    assert "ed" not in scene.read_by("md") and scene.read_by("md")["md"] == scene.to_dict()["md"]
    with pytest.raises(ValueError, match="engine 'lammps': allowed values are 'md', 'ed'"):
        scene.read_by("lammps")
