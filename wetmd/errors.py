"""The errors a run raises: the CLI maps each to its exit status (3, 130; `RunFileBusy`, an
OSError, 2)."""


class SimulationError(RuntimeError):
    """A run that can no longer be trusted (NaN, energy balance broken, overlap, overflow)."""


class Interrupted(RuntimeError):
    """The run stopped cleanly on SIGINT or SIGTERM after writing a checkpoint."""


class RunFileBusy(OSError):
    """Another process is writing the run file (it holds the file's writer lock)."""
