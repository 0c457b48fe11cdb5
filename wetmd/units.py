"""The units of both engines: the paper's dimensionless ones (docs/model.md).

Length in particle diameters d, mass in particle masses m, energy in the rupture
energy dE of the default scene, time in tau = d (m / dE)^(1/2).
"""

DIAMETER = 1.0
"""Particle diameter d [length]; the unit of length."""
MASS = 1.0
"""Particle mass m [mass]; the unit of mass."""
REDUCED_MASS = MASS / 2.0
"""Reduced mass mu = m / 2 [mass] of a pair of equal particles."""
