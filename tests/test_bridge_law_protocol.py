"""Every registered bridge law satisfies the `BridgeLaw` protocol, and no code outside
`wetmd.kernels.bridge_laws` tells the laws apart by name."""

import ast
import math
from pathlib import Path

import pytest
from wetmd.kernels.bridge_laws import KINDS, REGISTRY, BridgeLaw
from wetmd.kernels.laws import cumulative, profile

from wetmd.scene import Scene

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", REGISTRY)
def test_each_law_declares_the_protocol(name):
    law = REGISTRY[name]
    assert isinstance(law, BridgeLaw)
    assert law.NAME == name and law.KIND in KINDS
    assert isinstance(law.SUMMARY, str) and law.SUMMARY
    assert all(isinstance(getattr(law, trait), bool) for trait in ("USES_WIDTH", "FLAT", "JUMPS"))
    assert isinstance(law.STEPS_PER_CONTACT, int) and law.STEPS_PER_CONTACT > 0
    assert law.STEEP_STEPS is None or law.STEEP_STEPS > 0
    assert set(law.DEFAULT_SHELL_WIDTH) == {"thin", "thick"}
    constants = law.launch_constants(1.07, 0.0)
    assert tuple(constants) == law.CONSTANTS and all(math.isfinite(v) and v > 0 for v in constants.values())


@pytest.mark.parametrize("name", REGISTRY)
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_each_law_places_its_bridge_between_contact_and_beyond(name, film):
    """r_f <= r_r, the bridge formed no farther out than it ruptures, and at contact for the
    thin film; the rupture distance is the scene's d_c or beyond it by the shell."""
    md = Scene.default()["md"]
    formation, rupture, width = REGISTRY[name].distances(film, 1.07, 0.02, md)
    assert 1.0 <= formation <= rupture and rupture in (1.07, 1.07 + width)
    if film == "thin":
        assert formation == 1.0


@pytest.mark.parametrize("name", REGISTRY)
def test_a_force_law_has_a_profile_whose_integral_is_its_cumulative_work(name):
    """Phi(r) - Phi(d) against the trapezoid of f on [d, d_c] (the events' law: both zero)."""
    dc, w = 1.07, 0.02
    n = 20000
    grid = [1.0 + (dc - 1.0) * k / n for k in range(n + 1)]
    values = [profile(name, r, dc, w) for r in grid]
    trapezoid = sum(0.5 * (a + b) * (dc - 1.0) / n for a, b in zip(values, values[1:]))
    assert cumulative(name, dc, dc, w) == pytest.approx(trapezoid, rel=1e-6, abs=1e-12)
    assert (REGISTRY[name].KIND == "events") == (cumulative(name, dc, dc, w) == 0.0)


def law_name_comparisons(path: Path, root: Path = ROOT) -> list[str]:
    """Places in `path` where a string naming a registered law is compared (==, !=, in)."""
    names = set(REGISTRY)
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Compare):
            for operand in [node.left, *node.comparators]:
                if isinstance(operand, ast.Constant) and operand.value in names:
                    found.append(f"{path.relative_to(root)}:{node.lineno}")
                if isinstance(operand, (ast.Tuple, ast.List, ast.Set)) and any(
                        isinstance(e, ast.Constant) and e.value in names for e in operand.elts):
                    found.append(f"{path.relative_to(root)}:{node.lineno}")
    return found


def test_no_law_is_compared_by_name_outside_its_package():
    sources = [p for folder in ("wetmd", "kernels") for p in (ROOT / folder).rglob("*.py")
               if "bridge_laws" not in p.parts]
    assert sources
    assert [place for path in sources for place in law_name_comparisons(path)] == []


def test_the_name_check_finds_a_comparison(tmp_path):
    """The check above can fail: a comparison with a law's name is found."""
    source = tmp_path / "probe.py"
    source.write_text('def f(law):\n    return law == "well" or law in ("shell", "x")\n')
    assert law_name_comparisons(source, tmp_path) == ["probe.py:2", "probe.py:2"]
