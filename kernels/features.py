"""What the MD kernels are compiled for: one generated variant per distinct `Features`."""

from typing import NamedTuple


class Features(NamedTuple):
    """The structure the generated code depends on (`wetmd.md.model.MDModel.features`);
    every float reaches the kernels at launch instead (`wetmd.kernels.params`)."""

    precision: str  # "float64" or "float32"
    periodic_z: bool  # periodic in z, else elastic walls
    wet: bool  # bridges at all (dE > 0)
    law: str  # the force law (`wetmd.scene.FORCE_LAWS`), "none" for a dry gas
    core: str  # "linear" or "hertz"
    layout: str  # the neighbour list: "half" (each pair once, the CPU) or "full" (both rows, CUDA)
