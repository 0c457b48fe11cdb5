"""Fixtures shared by the suite (helpers to import live in tests/helpers.py)."""

import numpy as np
import pytest
from helpers import CLUSTERED_REFERENCE


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def clustered_cache(tmp_path_factory):
    """WETMD_STATE_CACHE set (by a session-wide MonkeyPatch, undone at the end) to a folder
    that holds the 64-particle clustered reference at 1.5 t0 (made once per session by the
    event-driven engine, a few seconds)."""
    from wetmd.clustered import clustered

    folder = tmp_path_factory.mktemp("clustered")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("WETMD_STATE_CACHE", str(folder))
        clustered(CLUSTERED_REFERENCE, reference=CLUSTERED_REFERENCE)
        yield folder
