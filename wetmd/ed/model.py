"""The event-driven engine's parameters resolved from a scene, and its checks of it.

`EDModel.of(scene)` is what the engine reads (nothing else of the scene): the square
well (d_c, dE, the film), the cores' restitution, the box and the cell grid of the event
search. Frozen; recorded whole in the run file (``ed_model.<field>``), so that a rerun
reuses a finished run only where the resolved parameters are the same.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..records import FileRecord
from ..scene import Scene


@dataclass(frozen=True)
class EDModel(FileRecord):
    PREFIX = "ed_model."
    film: str  # "thin": bridges form at contact; "thick": within d_c
    rupture_distance: float  # d_c [d]
    rupture_energy: float  # dE
    restitution: float  # of the cores' normal velocity
    periodic_z: bool
    length: float  # box edge L [d]
    cell_size: float  # edge of the event search's cells [d], at least d_c
    cells: int  # cells per box edge

    @classmethod
    def of(cls, scene: Scene) -> "EDModel":
        """The resolved parameters, or a ValueError naming the key, the value and what is allowed."""
        dc, length = scene.rupture_distance, scene.box_length
        if length <= 2.0 * dc:
            raise ValueError(
                f"system.n_particles = {scene.n_particles}: box length {length:.4g} is too small for the event-driven "
                f"engine, whose pairs must be nearer than L/2; allowed is L > 2 * rupture_distance = {2 * dc:.4g}: "
                "add particles or lower volume_fraction"
            )
        cell = scene["ed"]["cell_size"]
        if cell is not None and not dc <= cell <= length / 3.0:
            raise ValueError(
                f"ed.cell_size = {cell!r}: allowed is rupture_distance = {dc} <= cell_size <= L/3 = {length / 3:.4g}"
            )
        cell = cell or dc
        return cls(film=scene["capillary"]["film"], rupture_distance=dc, rupture_energy=scene.rupture_energy,
                   restitution=scene["contact"]["restitution"], periodic_z=scene.periodic_z, length=length,
                   cell_size=cell, cells=max(1, int(length // cell)))
