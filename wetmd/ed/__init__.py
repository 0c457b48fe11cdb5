"""The event-driven reference: the paper's exact model in pure Python and numpy."""

from .engine import EventDrivenEngine

__all__ = ["EventDrivenEngine"]
