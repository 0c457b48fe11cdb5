"""Warp kernels of the MD engine, built per feature set by `build_kernels`.

One module per concept: `params` (the launch parameters), `geometry` (the minimum
image, and the neighbour slot that keeps a pair's image), `forces` (force laws and the
force kernel, which carries the bridge state in the order of the list rows: bridged
pairs first), `integrator` (velocity Verlet), `well_events` (the square well's events at
d_c, in time order), `neighbors` (rebuild plan, wrap into the box, Verlet list,
reorder), `bridges` (the bridge table that carries bridges through rebuilds); this
module puts one feature set's kernels together into one Warp module.
Three layers (as in Newton's and jax-md's soft-sphere code): `@wp.func` force laws on scalars,
`@wp.kernel` loops over particles and their neighbours, and the host launchers in
`wetmd.md`, the only callers: `neighbors.NeighborList` (the list kernels and the
reorder), `bridges.BridgeTable` (the bridge table), `engine.MDEngine` (integrator and
force kernel).

Only structure is compiled in (`wetmd.md.model.MDModel.features`: precision, walls or
periodic, wet or dry, force law, core law): branches a run does not use are
removed by ``wp.static`` and each feature set is one Warp module (named by a digest of
the features, so Warp's disk cache finds it again in the next process). Every float
(box edge, stiffness, d_c, shell width, the bridge constants, the list radius, the grid)
reaches the kernels at launch in one `params_struct` value, and the time step as an
argument: runs that differ in N, phi, d_c, dE, stiffness, dt or w compile nothing new,
and a parameter may change during a run.

Each thread writes only its own particle's rows (deterministic; the one atomic, the
append to the list of particles with neighbours, orders that list and changes no
result). A pair's bridge decision depends only on its distance, computed identically by both
particles (the minimum-image displacement is odd in (i, j)), so the two rows of a
bridge always agree.

Device-side decisions: ``rebuild[0]`` is set when some particle moved more than half
the skin (the list rebuild runs on it, on the device under ``wp.capture_if`` or after
one host read); `plan_rebuild` counts rebuilds and decides the reorder.

Error flags: `wetmd.kernels.flags` (an int32 array the kernels write, the host checks).
"""


import hashlib
from dataclasses import dataclass
from functools import lru_cache

from .bridge_laws import has_events
from .bridges import bridge_kernels
from .features import Features
from .flags import FLAG_COUNT, flag_error
from .forces import (
    Payments,
    forces_kernel,
    idle_kernel,
    listed_func,
    payment_kernels,
    slot_funcs,
)
from .geometry import geometry_funcs
from .integrator import integrator_kernels
from .neighbors import REBUILDS, SINCE_SORT, SORT_INTERVAL, neighbor_kernels
from .params import fill_params, params_struct, scalar_type, vector_type
from .well_events import WellKernels, well_kernels, well_struct

__all__ = ["FLAG_COUNT", "Kernels", "REBUILDS", "SINCE_SORT", "flag_error",
           "SORT_INTERVAL", "build_kernels", "fill_params", "params_struct", "scalar_type", "vector_type",
           "well_struct"]


@dataclass(frozen=True)
class Kernels:
    """The kernels of one variant."""

    kick_drift: object
    kick: object
    plan_rebuild: object
    wrap: object
    bin_cells: object
    mark_cells: object
    build_neighbors: object
    forces: object
    forces_and_energy: object
    clear_idle: object
    sort_keys: object
    invert: object
    permute: object
    collect_bridges: object
    remap_bridges: object
    well_drift: object  # the well law's drift of the particles its events moved (`WellDrift`); None otherwise
    well: WellKernels | None  # the well law's events at d_c (`wetmd.kernels.well_events`); None for the other laws
    apply_jumps: object  # a wet gas: the missed work of the step's crossings (force jumps, contacts begun); else None
    settle_exits: object  # the laws without force jumps: the missed work of the contacts ended; None otherwise
    rename_events: object  # a wet gas: the pairs owed work renamed by a reorder; None otherwise
    clear_count: object  # CUDA: clears a list's count after the kernel that paid it (the CPU's clears itself)


@lru_cache(maxsize=None)
def build_kernels(features: Features) -> Kernels:
    """Generate the kernels of one feature set (`MDModel.features`), once per process, all in
    one Warp module named by a digest of the features (Warp's disk cache finds it again)."""
    precision, periodic_z = features.precision, features.periodic_z
    module = "wetmd_md_" + hashlib.sha1(repr(tuple(features)).encode()).hexdigest()[:16]
    geometry = geometry_funcs(scalar_type(precision), vector_type(precision), periodic_z)
    integrator = integrator_kernels(features, module)
    lists = neighbor_kernels(features, module, geometry.minimum_image, geometry.pack_slot)
    table = bridge_kernels(features, module)
    well_events = well_kernels(features, module, geometry.minimum_image, geometry.slot_displacement,
                               slot_funcs(features.wet), listed_func()) if has_events(features) else None
    # every wet law pays missed work: at its jumps or its contacts
    payments = payment_kernels(features, module, geometry.minimum_image) if features.wet else Payments(
        None, None, None, None)
    return Kernels(
        kick_drift=integrator.kick_drift, kick=integrator.kick, plan_rebuild=lists.plan_rebuild, wrap=lists.wrap,
        bin_cells=lists.bin_cells, mark_cells=lists.mark_cells, build_neighbors=lists.build_neighbors,
        forces=forces_kernel(features, module, geometry.slot_displacement, with_energy=False),
        forces_and_energy=forces_kernel(features, module, geometry.slot_displacement, with_energy=True),
        clear_idle=idle_kernel(features, module), sort_keys=lists.sort_keys, invert=lists.invert,
        permute=lists.permute, collect_bridges=table.collect_bridges, remap_bridges=table.remap_bridges,
        well_drift=integrator.well_drift, well=well_events, apply_jumps=payments.apply_jumps,
        settle_exits=payments.settle_exits, rename_events=payments.rename_events, clear_count=payments.clear_count)
