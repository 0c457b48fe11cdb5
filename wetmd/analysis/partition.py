"""Energy partition among cluster translation, rotation and internal motion (Eqs. 13-18).

For cluster i of mass M_i (particles of mass m) with centre-of-mass velocity V_i:
  * translation: T_tr = (1 / (3 n_cl)) sum_i M_i |V_i|^2 (three degrees of freedom each);
  * rotation: E_rot,i = L_i^T I_i^+ L_i / 2 from the angular momentum L_i and inertia
    tensor I_i about the centre of mass (pseudo-inverse: a dimer or any straight chain
    has f_rot = 2, other clusters of three or more f_rot = 3, singles 0);
    T_rot = 2 sum E_rot,i / sum f_rot,i;
  * internal: the rest of the kinetic energy over f_int,i = 3 m_i - 3 - f_rot,i
    degrees of freedom, T_int = 2 E_int / sum f_int,i.

Percolating clusters (and their particles) are left out of all three: a cluster that
wraps around the box has no centre of mass or inertia tensor of its own (its rotation
would depend on the tree used to unwrap it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..units import MASS
from .clusters import Clusters

COLLINEAR_TOLERANCE = 1e-8
"""Relative size of the smallest principal moment below which a cluster counts as straight
(the default of `cluster_energies`)."""


@dataclass(frozen=True)
class Partition:
    """Temperatures [energy] and degrees of freedom of the three kinds of motion."""

    T_tr: float
    T_rot: float
    T_int: float
    f_tr: int
    f_rot: int
    f_int: int
    E_tr: float
    E_rot: float
    E_int: float


def _per_cluster(labels, count, values):
    """Sum rows of `values` (N, ...) per cluster: shape (count, ...)."""
    flat = values.reshape(len(values), -1)
    out = np.stack([np.bincount(labels, flat[:, k], count) for k in range(flat.shape[1])], axis=1)
    return out.reshape((count,) + values.shape[1:])


@dataclass(frozen=True)
class ClusterEnergies:
    """Kinetic energy [energy] of each cluster that does not percolate, split three ways,
    with its mass [particles] and rotational degrees of freedom (arrays of one row per cluster)."""

    masses: np.ndarray
    E_tr: np.ndarray
    E_rot: np.ndarray
    E_kin: np.ndarray
    f_rot: np.ndarray

    def partition(self, select: np.ndarray | None = None) -> Partition:
        """The partition over the clusters `select` picks (a boolean mask; default: all)."""
        keep = np.ones(len(self.masses), dtype=bool) if select is None else np.asarray(select, dtype=bool)
        masses, f_rot = self.masses[keep], self.f_rot[keep]
        e_tr, e_rot = float(self.E_tr[keep].sum()), float(self.E_rot[keep].sum())
        e_int = float(self.E_kin[keep].sum()) - e_tr - e_rot
        f_tr, f_rot_total = 3 * len(masses), int(f_rot.sum())
        f_int = int(np.sum(3 * masses - 3 - f_rot))
        return Partition(
            T_tr=2 * e_tr / f_tr if f_tr else 0.0, T_rot=2 * e_rot / f_rot_total if f_rot_total else 0.0,
            T_int=2 * e_int / f_int if f_int else 0.0, f_tr=f_tr, f_rot=f_rot_total, f_int=f_int,
            E_tr=e_tr, E_rot=e_rot, E_int=e_int,
        )


def cluster_energies(clusters: Clusters, collinear_tolerance: float = COLLINEAR_TOLERANCE) -> ClusterEnergies:
    """Per-cluster translational, rotational and total kinetic energy of `clusters.state`
    (after `clusters.compute`), over the clusters that do not percolate; a cluster whose
    smallest principal moment is under `collinear_tolerance` times its largest counts as
    straight (f_rot = 2, no rotation about its axis)."""
    whole = ~clusters.percolating
    kept = whole[clusters.labels]
    relabel = np.cumsum(whole) - 1
    labels, count, masses = relabel[clusters.labels[kept]], int(whole.sum()), clusters.masses[whole]
    v = clusters.state.velocities[kept]
    if count == 0:
        empty = np.zeros(0)
        return ClusterEnergies(masses, empty, empty, empty, np.zeros(0, dtype=int))
    cluster_mass = MASS * masses.astype(float)
    momentum = _per_cluster(labels, count, MASS * v)
    com_velocity = momentum / cluster_mass[:, None]
    e_tr = 0.5 * cluster_mass * np.einsum("ij,ij->i", com_velocity, com_velocity)

    r = clusters.unwrapped[kept] - clusters.centres_of_mass()[whole][labels]
    u = v - com_velocity[labels]
    angular = _per_cluster(labels, count, MASS * np.cross(r, u))
    r2 = np.einsum("ij,ij->i", r, r)
    inertia = _per_cluster(labels, count, MASS * (r2[:, None, None] * np.eye(3) - r[:, :, None] * r[:, None, :]))
    moments = np.linalg.eigvalsh(inertia)
    scale = np.maximum(moments[:, -1], 1e-300)
    rank = np.sum(moments > collinear_tolerance * scale[:, None], axis=1)
    f_rot = np.where(masses == 1, 0, np.where(rank >= 3, 3, 2))
    multi = masses > 1
    e_rot = np.zeros(count)
    if multi.any():
        pinv = np.linalg.pinv(inertia[multi], rcond=collinear_tolerance, hermitian=True)
        e_rot[multi] = 0.5 * np.einsum("ci,cij,cj->c", angular[multi], pinv, angular[multi])
    e_kin = 0.5 * MASS * _per_cluster(labels, count, np.einsum("ij,ij->i", v, v))
    return ClusterEnergies(masses, e_tr, e_rot, e_kin, f_rot)


def energy_partition(clusters: Clusters) -> Partition:
    """Partition of the kinetic energy of `clusters.state` (after `clusters.compute`), over
    the clusters that do not percolate."""
    return cluster_energies(clusters).partition()
