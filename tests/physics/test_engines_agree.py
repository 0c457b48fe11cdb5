"""MD against the event-driven reference from the same initial state.

Both square-well laws: N = 600, phi = 1.95 %, T0 = 45, to t = 0.2 t0 (about 7000
ruptures); the defaults also to t0 (last test). Tolerances:
thin film 1.5 % of T (both engines follow T0 (1 - t/t0)^2; their trajectories decorrelate,
so the difference is statistical, about 0.5 % here); thick film 3 %: the MD forms
bridges at r_f = d_c - w = 1.06 (the thick-film default w = 0.01) instead of d_c = 1.07,
a cross-section smaller by (1.06 / 1.07)^2, so it cools slower (1.7 % at 0.2 t0 with
w = 0.02, about half that now), a systematic error that vanishes as md.shell_width -> 0.
"""

import numpy as np
import pytest

from wetmd.ed import EventDrivenEngine
from wetmd.initial import initial_state
from wetmd.md import MDEngine
from wetmd.scene import Scene

FRACTIONS = (0.05, 0.1, 0.15, 0.2)


def cooling(engine_type, scene, state):
    engine = engine_type(scene, state)
    out = []
    for f in FRACTIONS:
        engine.advance_to(f * scene.t0)
        out.append(engine.state().temperature() / scene["system"]["temperature"])
    return np.array(out)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["shell", "well"])
@pytest.mark.parametrize("film, tolerance", [("thin", 0.015), ("thick", 0.03)])
def test_md_follows_event_driven_cooling(film, tolerance, law):
    """Both shell and well laws, walls in z (the well law's rule must decide every bridged
    pair beyond d_c, also where a wall turned one of it during the drift: a bridge lost
    from the list stops the run)."""
    scene = Scene.from_dict({"system": {"n_particles": 600}, "capillary": {"film": film}})
    state = initial_state(scene)
    ed = cooling(EventDrivenEngine, scene, state)
    md = cooling(MDEngine, scene.replace(md={"force_law": law}), state)
    np.testing.assert_allclose(md, ed, rtol=tolerance)
    # and both lie on the early law
    np.testing.assert_allclose(ed, [(1 - f) ** 2 for f in FRACTIONS], rtol=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("film", ["thin", "thick"])
def test_md_at_its_defaults_follows_event_driven_to_t0(film):
    """The MD at every default (the well law, the adaptive core, which softens to its floor,
    level 5, as the gas cools) against the event-driven engine from the same state, to t0:
    t0 fitted on t <= t0/2 within 2 %, and T's mean deviation up to 0.75 t0 within 3 %, each
    sample within 6 %. One seed of N = 600: the event-driven engine's own seeds scatter by
    +-3.5 % in T at 0.7 t0, and the thick film's MD forms its bridges at d_c - w, a
    cross-section (1.06 / 1.07)^2 smaller, so it runs warm by about 2 % there (four seeds:
    +2.9 %, +2.3 % at 0.5 t0). Measured on this seed (thin / thick): t0 +0.9 % / +1.4 %, T
    mean +1.0 % / +2.1 %, largest +2.3 % / +5.2 %."""
    from wetmd.analysis.cooling import fit_t0

    scene = Scene.from_dict({"system": {"n_particles": 600}, "capillary": {"film": film}})
    state = initial_state(scene)
    fractions = np.linspace(0.05, 1.0, 20)
    curves = {}
    for name, engine_type in (("ed", EventDrivenEngine), ("md", MDEngine)):
        engine = engine_type(scene, state)
        temperatures = []
        for f in fractions:
            engine.advance_to(f * scene.t0)
            temperatures.append(engine.state().temperature())
        curves[name] = np.array(temperatures)
    assert engine.model.force_law == "well" and engine.model.level == 5
    t0 = {name: fit_t0(fractions * scene.t0, curve, scene["system"]["temperature"], 0.5 * scene.t0)
          for name, curve in curves.items()}
    assert t0["md"] / t0["ed"] == pytest.approx(1.0, abs=0.02)
    early = fractions <= 0.75
    deviation = curves["md"][early] / curves["ed"][early] - 1.0
    assert abs(deviation.mean()) < 0.03 and np.abs(deviation).max() < 0.06
