"""Energy partition among cluster translation, rotation and internal motion (Eqs. 13-18).

For cluster i of mass M_i (particles of mass m) with centre-of-mass velocity V_i:
  * translation: T_tr = (1 / (3 n_cl)) sum_i M_i |V_i|^2 (three degrees of freedom each);
  * rotation: E_rot,i = L_i^T I_i^+ L_i / 2 from the angular momentum L_i and inertia
    tensor I_i about the centre of mass (pseudo-inverse: a dimer or any straight chain
    has f_rot = 2, other clusters of three or more f_rot = 3, singles 0);
    T_rot = 2 sum E_rot,i / sum f_rot,i;
  * internal: the rest of the kinetic energy over f_int,i = 3 m_i - 3 - f_rot,i
    degrees of freedom, T_int = 2 E_int / sum f_int,i.

The paper's partition divides all 3N degrees of freedom (its Fig. 5), percolating
clusters included, and so does `energy_partition` by default. A cluster that wraps around
the box has a centre-of-mass velocity (the mean of its particles' velocities needs no
positions) but no rigid rotation (no axis survives the periodic wrap): it counts 3
translational degrees of freedom, none rotational, and 3 M - 3 internal. With
``include_percolating=False`` percolating clusters and their particles are left out (the
former variant: after percolation it describes only the small clusters left). A
temperature with no degrees of freedom is NaN.
"""

from __future__ import annotations

import math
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
    """Kinetic energy [energy] of each cluster, split three ways, with its mass [particles]
    and rotational degrees of freedom (arrays of one row per cluster)."""

    masses: np.ndarray
    E_tr: np.ndarray
    E_rot: np.ndarray
    E_kin: np.ndarray
    f_rot: np.ndarray

    def partition(self, select: np.ndarray | None = None) -> Partition:
        """The partition over the clusters `select` picks (a boolean mask; default: all);
        NaN for a temperature without degrees of freedom."""
        keep = np.ones(len(self.masses), dtype=bool) if select is None else np.asarray(select, dtype=bool)
        masses, f_rot = self.masses[keep], self.f_rot[keep]
        e_tr, e_rot = float(self.E_tr[keep].sum()), float(self.E_rot[keep].sum())
        e_int = float(self.E_kin[keep].sum()) - e_tr - e_rot
        f_tr, f_rot_total = 3 * len(masses), int(f_rot.sum())
        f_int = int(np.sum(3 * masses - 3 - f_rot))

        def temperature(energy, dof):
            return 2 * energy / dof if dof else math.nan

        return Partition(
            T_tr=temperature(e_tr, f_tr), T_rot=temperature(e_rot, f_rot_total), T_int=temperature(e_int, f_int),
            f_tr=f_tr, f_rot=f_rot_total, f_int=f_int, E_tr=e_tr, E_rot=e_rot, E_int=e_int,
        )


def cluster_energies(clusters: Clusters, collinear_tolerance: float = COLLINEAR_TOLERANCE) -> ClusterEnergies:
    """Per-cluster translational, rotational and total kinetic energy of `clusters.state`
    (after `clusters.compute`), one row per cluster in the order of `clusters.masses` (a
    percolating one translates but does not rotate: module doc); a cluster whose smallest
    principal moment is under `collinear_tolerance` times its largest counts as straight
    (f_rot = 2, no rotation about its axis)."""
    labels, count, masses = clusters.labels, len(clusters.masses), clusters.masses
    v = clusters.state.velocities
    if count == 0:
        empty = np.zeros(0)
        return ClusterEnergies(masses, empty, empty, empty, np.zeros(0, dtype=int))
    cluster_mass = MASS * masses.astype(float)
    momentum = _per_cluster(labels, count, MASS * v)
    com_velocity = momentum / cluster_mass[:, None]
    e_tr = 0.5 * cluster_mass * np.einsum("ij,ij->i", com_velocity, com_velocity)
    e_kin = 0.5 * MASS * _per_cluster(labels, count, np.einsum("ij,ij->i", v, v))

    rigid = ~clusters.percolating  # the clusters that can rotate
    f_rot = np.zeros(count, dtype=int)
    e_rot = np.zeros(count)
    if rigid.any():
        on_rigid = rigid[labels]
        inner = (np.cumsum(rigid) - 1)[labels[on_rigid]]
        n_rigid = int(rigid.sum())
        r = clusters.unwrapped[on_rigid] - clusters.centres_of_mass()[rigid][inner]
        u = v[on_rigid] - com_velocity[rigid][inner]
        angular = _per_cluster(inner, n_rigid, MASS * np.cross(r, u))
        r2 = np.einsum("ij,ij->i", r, r)
        inertia = _per_cluster(inner, n_rigid, MASS * (r2[:, None, None] * np.eye(3) - r[:, :, None] * r[:, None, :]))
        moments = np.linalg.eigvalsh(inertia)
        scale = np.maximum(moments[:, -1], 1e-300)
        rank = np.sum(moments > collinear_tolerance * scale[:, None], axis=1)
        rigid_masses = masses[rigid]
        f_rigid = np.where(rigid_masses == 1, 0, np.where(rank >= 3, 3, 2))
        e_rigid = np.zeros(n_rigid)
        multi = rigid_masses > 1
        if multi.any():
            pinv = np.linalg.pinv(inertia[multi], rcond=collinear_tolerance, hermitian=True)
            e_rigid[multi] = 0.5 * np.einsum("ci,cij,cj->c", angular[multi], pinv, angular[multi])
        f_rot[rigid], e_rot[rigid] = f_rigid, e_rigid
    return ClusterEnergies(masses, e_tr, e_rot, e_kin, f_rot)


def energy_partition(clusters: Clusters, include_percolating: bool = True) -> Partition:
    """Partition of the kinetic energy of `clusters.state` (after `clusters.compute`) over
    every cluster (the paper's), or with `include_percolating` false over the clusters that
    do not percolate."""
    return cluster_energies(clusters).partition(None if include_percolating else ~clusters.percolating)
