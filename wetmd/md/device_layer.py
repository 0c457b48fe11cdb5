"""One MD engine's device side, built together: its arrays (`MDState`), neighbour list,
bridge table and step (`Stepper`) for one `MDModel`, with the host reads the engine's
read-outs make. Units: positions [d], velocities [d / tau], forces [dE / d], energies [dE]."""

from __future__ import annotations

import numpy as np

from ..box import Box
from ..state import State
from .bridges import BridgeTable
from .device_state import MDState
from .model import MDModel
from .neighbors import NeighborList
from .stepper import Stepper
from .warp_runtime import device


class DeviceLayer:
    """The device side of one engine.

    Args:
        wp: the Warp module. model: the `MDModel` at the starting level. box: the `Box`.
        state: the initial state; its bridges are loaded into the bridge table with their
            stiffness `latches` (a checkpoint's; None: none latched).

    Attributes: ``arrays`` (`MDState`), ``neighbors`` (`NeighborList`), ``table``
    (`BridgeTable`), ``stepper`` (`Stepper`), ``device`` (the Warp device).
    """

    def __init__(self, wp, model: MDModel, box: Box, state: State, latches=None):
        from ..kernels.md import build_kernels, fill_params

        kernels = build_kernels(model.features)
        self.wp, self.params, self.device = wp, fill_params(model), device(wp, model.device)
        self.table = BridgeTable(wp, kernels, self.device, self.params, state.n_particles, model.max_bridges,
                                 model.wet, model.half_list, model.precision)
        self.table.load(state.bridges, latches)
        self.arrays = MDState(wp, model, kernels, self.device, box, state, self.table.slots.bridged_slots)
        self.neighbors = NeighborList(wp, kernels, model, self.device, self.params, self.arrays.particles,
                                      self.table, self.arrays.flags)
        self.stepper = Stepper(wp, kernels, self.device, self.params, self.arrays, self.neighbors, self.table)

    def start(self, dt: float, steps_taken: int, rebuilds: int | None) -> None:
        """Record the launches at `dt` [tau], build the list from the table's bridges and
        compute the forces; `rebuilds` the count to go on from (None: a new run's 0, the
        start-up rebuild not counted either way)."""
        self.stepper.record(dt, steps_taken)
        self.stepper.rebuild(forced=True, collect=False)  # the table holds the initial bridges
        if rebuilds is not None:
            self.neighbors.rebuilds = rebuilds
        self.stepper.read_out_forces()

    def set_model(self, model: MDModel, steps_taken: int) -> None:
        """Take `model`'s launch parameters and dt (a change of the core's level): the
        launches recorded again, the graph captured again at its next use."""
        from ..kernels.md import fill_params

        fill_params(model, into=self.params)  # the one value the list, the table and the launches hold
        self.stepper.record(model.dt, steps_taken)
        self.stepper.bound_speeds()  # they grow with dt

    def refresh(self) -> None:
        """Rebuild the list and recompute the forces at the present positions (idempotent
        there: only the neighbour order, and so the rounding of force sums, is reset)."""
        self.stepper.rebuild(forced=True)
        self.stepper.read_out_forces()

    def wait(self) -> None:
        """Wait until the device has done the work launched so far."""
        self.wp.synchronize_device(self.device)

    def flags(self) -> np.ndarray:
        """The error flags (`wetmd.kernels.flags`), a host read."""
        return self.arrays.flags.numpy()

    def bridges(self) -> tuple[np.ndarray, np.ndarray]:
        """(the bridged pairs in particle ids, their stiffness latches), collected from the
        list slots into the table now (a table overflow raises its flag here)."""
        self.table.collect(self.neighbors.rows, self.arrays.flags)
        return self.table.pairs_and_latches(self.arrays.particles.ids.numpy())

    def particles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, images) in particle order, in the device's precision."""
        p, by_id = self.arrays.particles, self.arrays.by_id
        return by_id(p.x), by_id(p.v), by_id(p.image)

    def potential_energy(self) -> float:
        """E_pot now [dE], summed in particle order. The steps compute forces only; the
        energy kernel runs here, at the positions of the last step's forces, which it leaves
        as they are (the force kernel is idempotent there)."""
        self.stepper.read_out_forces()
        return float(self.arrays.by_id(self.arrays.potential).astype(np.float64).sum())

    def ruptures(self) -> int:
        """Ruptures the device has counted since the engine began."""
        return int(self.arrays.particles.ruptures.numpy().sum())

    def take_max_overlap(self) -> float:
        """The deepest core overlap [d] since the last call, which starts a new interval."""
        overlap = self.arrays.particles.overlap
        worst = float(overlap.numpy().max())
        overlap.zero_()
        return worst
