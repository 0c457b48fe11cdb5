"""Warp kernels of wetmd, installed as ``wetmd.kernels``.

`laws` holds the force laws in plain Python (no Warp import); `md` generates the
Warp kernels and is imported only by the MD engine.
"""
