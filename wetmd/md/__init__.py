"""The time-stepped MD engine in NVIDIA Warp (host side; kernels in `wetmd.kernels`)."""

from .engine import MDEngine

__all__ = ["MDEngine"]
