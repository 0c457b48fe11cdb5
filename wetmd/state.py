"""State: what changes in time, held in host (numpy) arrays.

Both engines take a `State` in and hand one out, so runs can start from the same
initial condition and be compared, checkpointed and analysed alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .units import MASS


@dataclass
class State:
    """Particle positions and velocities, the bridge table, and the counters.

    Attributes:
        positions: centres [d], shape (N, 3), wrapped into the box [0, L) on periodic axes.
        velocities: [d / time], shape (N, 3).
        box_length: edge L of the cubic box [d].
        images: periodic image counts, shape (N, 3) int; unwrapped = positions + images * L.
        bridges: bridged pairs (i, j) with i < j, shape (B, 2) int, sorted.
        time: simulation time [time].
        step: MD steps or ED events processed so far.
        ruptures: bridges ruptured so far.
        dissipated: energy dissipated so far [energy] (ruptures, plus core losses if e < 1).
        stiffness: the MD's core stiffness in force at this state [dE / d^2] (its adaptive
            core), where the source records it; None otherwise.
    """

    positions: np.ndarray
    velocities: np.ndarray
    box_length: float
    images: np.ndarray = None
    bridges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    time: float = 0.0
    step: int = 0
    ruptures: int = 0
    dissipated: float = 0.0
    stiffness: float | None = None

    def __post_init__(self):
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float64)
        self.velocities = np.ascontiguousarray(self.velocities, dtype=np.float64)
        n = len(self.positions)
        for name in ("positions", "velocities"):
            arr = getattr(self, name)
            if arr.shape != (n, 3):
                raise ValueError(f"State.{name}: shape {arr.shape}; expected ({n}, 3)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"State.{name}: contains NaN or infinite values")
        if self.images is None:
            self.images = np.zeros((n, 3), dtype=np.int64)
        self.images = np.asarray(self.images, dtype=np.int64).reshape(n, 3)
        self.bridges = normalise_pairs(self.bridges)

    @property
    def n_particles(self) -> int:
        return len(self.positions)

    def kinetic_energy(self) -> float:
        """E_kin = sum m |v|^2 / 2 [energy]."""
        return 0.5 * MASS * float(np.einsum("ij,ij->", self.velocities, self.velocities))

    def temperature(self) -> float:
        """Granular temperature T = sum m |v|^2 / (3 N) [energy]."""
        return 2.0 * self.kinetic_energy() / (3.0 * self.n_particles)

    def unwrapped_positions(self) -> np.ndarray:
        return self.positions + self.images * self.box_length

    def copy(self) -> "State":
        return State(
            self.positions.copy(), self.velocities.copy(), self.box_length, self.images.copy(),
            self.bridges.copy(), self.time, self.step, self.ruptures, self.dissipated, self.stiffness,
        )


def normalise_pairs(pairs) -> np.ndarray:
    """Pairs as a sorted (B, 2) int64 array with i < j in each row."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    if len(pairs):
        pairs = np.unique(pairs, axis=0)
    return pairs
