"""MD against the event-driven reference from the same initial state.

N = 600, phi = 1.95 %, T0 = 45, to t = 0.2 t0 (about 7000 ruptures). Tolerances:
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
