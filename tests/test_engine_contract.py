"""The engine contract as code: both engines implement `simulation.Engine`, each saves and
restores its clock whole, and each resolves and checks its own keys in its model."""

import numpy as np
import pytest
from helpers import few_body_scene, pair_state

from wetmd.ed import EventDrivenEngine
from wetmd.ed.model import EDModel
from wetmd.md import MDEngine
from wetmd.md.clock import MDClock
from wetmd.simulation import Engine


@pytest.mark.parametrize("cls", [MDEngine, EventDrivenEngine])
def test_both_engines_implement_the_contract_and_restore_their_clock_whole(cls):
    scene = few_body_scene()
    engine = cls(scene, pair_state(scene, gap=1.02, speed=2.2))  # ruptures on the way
    assert isinstance(engine, Engine)
    engine.advance_to(0.3)
    engine.synchronize()
    saved = engine.checkpoint()
    restored = cls.restore(scene, saved)
    assert restored.clock() == engine.clock()  # the clock and ledger, whole
    assert restored.time == engine.time and restored.step == engine.step
    assert restored.state().ruptures == engine.state().ruptures == 1
    restored.advance_to(0.6)
    engine.advance_to(0.6)
    np.testing.assert_array_equal(restored.state().positions, engine.state().positions)


def test_an_old_md_checkpoint_without_level_or_steps_base_still_restores():
    saved = {"t_start": 1.5, "steps_taken": 10, "step_offset": 3, "rebuilds": 2, "ruptures": 4,
             "dissipated_before": 0.0, "wall_time": 1.0}
    assert MDClock.from_saved(saved) == MDClock(1.5, 10, 0, 3, 0, 2, 4, 0.0, 1.0)


def test_the_event_driven_model_resolves_the_cells_and_checks_its_keys():
    model = EDModel.of(few_body_scene(ed={"cell_size": 2.0}))
    assert model.cell_size == 2.0 and model.cells == int(model.length // 2.0)
    assert EDModel.from_metadata(model.metadata()) == model
    with pytest.raises(ValueError, match=r"ed\.cell_size = 0\.5: allowed is rupture_distance = 1\.07"):
        EDModel.of(few_body_scene(ed={"cell_size": 0.5}))


def test_a_finished_run_is_reused_only_for_the_same_resolved_event_driven_model(tmp_path):
    from wetmd.runner import is_complete, run_to_file

    scene = few_body_scene(run={"t_end": 0.1, "sample_interval": 0.05})
    path = tmp_path / "ed.h5md"
    run_to_file(scene, "ed", path, pair_state(scene, gap=1.02, speed=2.2))
    assert is_complete(path, scene)
    assert not is_complete(path, scene.replace(ed={"cell_size": 2.0}))  # another cell grid
