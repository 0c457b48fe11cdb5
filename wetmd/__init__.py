"""wetmd: freely cooling wet granular gases.

Two engines share one `Scene`, one `State` and one H5MD output format:
`wetmd.md` (time-stepped soft-sphere MD in NVIDIA Warp) and `wetmd.ed` (the exact
event-driven reference, pure Python). ``import wetmd`` stays light: Warp loads only
when the MD engine is used.
"""

__version__ = "0.1.0"

from .scene import Scene  # noqa: E402
from .state import State  # noqa: E402

__all__ = ["Scene", "State", "__version__"]
