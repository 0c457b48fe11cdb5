"""Analysis of run files of either engine: cooling laws, clusters, partition, structure."""

from .clusters import Clusters, fractal_dimension
from .cooling import early_law, fit_gamma, fit_t0
from .partition import energy_partition

__all__ = ["Clusters", "early_law", "energy_partition", "fit_gamma", "fit_t0", "fractal_dimension"]
