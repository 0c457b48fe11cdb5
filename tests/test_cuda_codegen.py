"""CUDA code generation, checked without a GPU: every MD kernel variant compiles to PTX.

Warp runs NVRTC on a CPU-only machine (`wp.compile_aot_module(..., use_ptx=True)`), so
each feature set (`MDModel.features`: precision x boundaries x wet/dry x force law x
core law) is compiled for sm_80 (A100) and sm_90 (H100, H200). This checks the
generated CUDA code, not its execution. The PTX is kept in pytest's cache folder of the
project (``.pytest_cache/d/ptx``; a temporary folder where that cache is off), never in
the user's home, so later runs compile only what changed.
"""

import itertools
import re
from pathlib import Path

import pytest
from wetmd.kernels.features import Features

from wetmd.scene import FORCE_LAWS as LAWS

pytestmark = [pytest.mark.cuda_codegen, pytest.mark.slow]

FEATURES = [  # CUDA runs the full list (the half list is the CPU's)
    Features(precision, periodic_z, wet, law if wet else "none", core, "full")
    for precision, periodic_z, wet, law, core in itertools.product(
        ("float64", "float32"), (False, True), (True, False), LAWS, ("linear", "hertz"))
    if wet or law == LAWS[0]
]


def _name(features):
    return (f"{features.precision}-{'periodic' if features.periodic_z else 'walls'}-"
            f"{features.law if features.wet else 'dry'}-{features.core}")


@pytest.fixture(scope="module")
def ptx_folder(request, tmp_path_factory):
    cache = getattr(request.config, "cache", None)
    return Path(cache.mkdir("ptx")) if cache is not None else tmp_path_factory.mktemp("ptx")


def test_every_feature_set_is_listed():
    from wetmd.md.model import MDModel
    from wetmd.scene import Scene

    seen = set()
    for film, law, core, boundaries, precision, de in itertools.product(
            ("thin", "thick"), LAWS, ("linear", "hertz"), ("walls-z", "periodic"), ("float64", "float32"), (1.0, 0.0)):
        scene = Scene.from_dict({"capillary": {"film": film, "rupture_energy": de}, "system": {"boundaries": boundaries},
                                 "md": {"force_law": law, "core": core, "precision": precision, "device": "cuda"},
                                 "run": {"t_unit": "time"}})
        seen.add(MDModel.of(scene).features)
    assert seen == set(FEATURES) and len(FEATURES) == 2 * 2 * (2 * len(LAWS) + 2)


@pytest.mark.parametrize("arch", [80, 90])
@pytest.mark.parametrize("features", FEATURES, ids=_name)
def test_kernels_compile_to_ptx(features, arch, ptx_folder):
    from dataclasses import fields

    from wetmd.kernels.md import build_kernels

    from wetmd.md.warp_runtime import init_warp

    wp = init_warp()
    built = build_kernels(features)
    groups = ("well", "well_drift")  # the well law's named groups of kernels
    kernels = {field.name: getattr(built, field.name) for field in fields(built) if field.name not in groups}
    for group in (getattr(built, name) for name in groups if getattr(built, name) is not None):
        kernels.update((field.name, getattr(group, field.name)) for field in fields(group))
    names = [name for name, kernel in kernels.items() if kernel is not None]
    from wetmd.kernels.bridge_laws import law

    # a wet gas: the missed work (apply_jumps, rename_events, clear_count); the laws without
    # force jumps: the contacts' ends (settle_exits); the well: its 11 event kernels and the
    # 3 of its drift (drift_joined, clear_shifts, bound_speeds)
    extra = 0 if not features.wet else 3 + int(not law(features.law).JUMPS) + 14 * (features.law == "well")
    assert len(names) == 15 + extra  # a dry gas: 15, the cell grid's bin_cells and mark_cells among them
    module = kernels["forces"].module
    assert all(kernels[name].module is module for name in names)  # one module per variant
    paths = [Path(p) for p in wp.compile_aot_module(module, arch=arch, module_dir=ptx_folder, use_ptx=True)]
    assert len(paths) == 1 and paths[0].suffix == ".ptx" and f"sm{arch}" in paths[0].name
    ptx = paths[0].read_bytes().decode("ascii", errors="replace")
    assert f".target sm_{arch}" in ptx
    entries = set(re.findall(r"\.entry (\w+)", ptx))
    for name in names:  # one CUDA entry point per kernel
        assert any(re.fullmatch(rf"\w*__{name}_[0-9a-f]+_cuda_kernel_forward", e) for e in entries), (name, entries)
