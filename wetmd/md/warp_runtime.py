"""Warp's start-up for the MD: quiet, with its kernel cache where the user wants it.

``WETMD_KERNEL_CACHE=/some/dir`` moves the compiled-kernel cache (Warp's own default
otherwise). Warp's native library prints to stderr while it starts, e.g. "Could not find
or load the NVIDIA CUDA driver" on every machine without a GPU; those lines are dropped,
so a CPU run prints nothing of Warp's. A CUDA device asked for where there is none is a
one-line error from `device` instead.
"""

from __future__ import annotations

import contextlib
import os
import sys


def init_warp():
    """Import and initialise Warp once, quietly; returns the `warp` module."""
    import warp as wp

    if not getattr(init_warp, "done", False):
        wp.config.log_level = wp.LOG_WARNING
        wp.config.verbose = False
        cache = os.environ.get("WETMD_KERNEL_CACHE")
        if cache:
            wp.config.kernel_cache_dir = cache
        with _native_stderr_dropped():
            wp.init()
        init_warp.done = True
    return wp


def device(wp, name: str):
    """The Warp device `name` ('cpu', 'cuda', 'cuda:N'), or a ValueError that lists the devices there are."""
    available = [str(d) for d in wp.get_devices()]
    if name == "cuda" and any(d.startswith("cuda") for d in available) or name in available:
        return wp.get_device(name)
    raise ValueError(f"md.device = {name!r}: not available on this machine; Warp found {available}"
                     + ("" if any(d.startswith("cuda") for d in available) else " (no CUDA driver or GPU)"))


@contextlib.contextmanager
def _native_stderr_dropped():
    """While active, file descriptor 2 (what native libraries write to) points to /dev/null."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
