"""The statistics of one full state that the engine comparisons hold side by side.

`snapshot_statistics` reads a state as the cluster analysis does (`Clusters`: bridged
pairs whose relative kinetic energy is below dE are bonded) and returns plain numbers
that two engines' runs from the same initial state can be paired on; the clusters'
masses and radii of gyration come with them, so a study can pool snapshots for the
fractal dimension (`fractal_dimension`), which one snapshot of a small gas seldom fixes.
"""

from __future__ import annotations

from ..box import Box
from .clusters import Clusters
from .partition import energy_partition


def snapshot_statistics(state, scene) -> dict:
    """Statistics of `state` in the box of `scene` (energies in dE units of `scene`):

    * ``temperature``: 2 E_kin / (3 N) [energy];
    * ``bridges_per_particle``: 2 x bridges / N;
    * ``ruptures_per_particle``: the state's rupture count / N (since its run began);
    * ``cluster_count``: clusters, singles included; ``mean_cluster_mass``: sum m^2 N_m / N;
    * ``largest_cluster_coordination``: mean bonds per particle of the largest cluster;
    * ``T_rot_over_T_tr``: the partition over every cluster, percolating ones included
      (`energy_partition`; NaN where either temperature has no degrees of freedom);
    * ``masses``, ``radii``: mass and r_g [d] of each cluster that does not percolate.
    """
    clusters = Clusters(Box.of(scene), scene.rupture_energy).compute(state)
    n = state.n_particles
    largest = clusters.labels == clusters.largest
    partition = energy_partition(clusters)
    whole = ~clusters.percolating
    return {"temperature": 2.0 * state.kinetic_energy() / (3.0 * n),
            "bridges_per_particle": 2.0 * len(state.bridges) / n,
            "ruptures_per_particle": state.ruptures / n,
            "cluster_count": int(clusters.count),
            "mean_cluster_mass": float(clusters.mean_mass),
            "largest_cluster_coordination": float(clusters.coordination()[largest].mean()),
            "T_rot_over_T_tr": float(partition.T_rot / partition.T_tr) if partition.T_tr > 0 else float("nan"),
            "masses": clusters.masses[whole].tolist(),
            "radii": clusters.radius_of_gyration()[whole].tolist()}
