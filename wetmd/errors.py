"""The errors a run raises: the CLI maps each to its exit status (3 and 130)."""


class SimulationError(RuntimeError):
    """A run that can no longer be trusted (NaN, energy balance broken, overlap, overflow)."""


class Interrupted(RuntimeError):
    """The run stopped cleanly on SIGINT or SIGTERM after writing a checkpoint."""
