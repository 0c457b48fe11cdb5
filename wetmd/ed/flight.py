"""Free-flight root finding for a pair: when does |dr + dv t| reach a radius?

All functions take the pair's relative position ``dr`` and velocity ``dv`` through
three scalars, ``b = dr . dv`` [d^2/time], ``a = dv . dv`` [d^2/time^2] and
``c = dr . dr - sigma^2`` [d^2], and return the time [time] from now, ``inf`` when
the radius is never reached. The forms used avoid the cancellation of the textbook
quadratic formula, and a pair already at (or, by rounding, just past) the radius and
moving the wrong way gets 0: it is never missed.
"""

from __future__ import annotations

import math

INF = math.inf


def time_to_reach_inward(b: float, a: float, c: float) -> float:
    """First time an approaching pair comes down to radius sigma (c > 0 outside).

    Used for core contact (sigma = d) and for the thick-film bridge formation
    (sigma = d_c). Returns 0 for a pair at or inside sigma that still approaches.
    """
    if b >= 0.0:
        return INF
    if c <= 0.0:
        return 0.0
    disc = b * b - a * c
    if disc <= 0.0:
        return INF
    return c / (-b + math.sqrt(disc))


def time_to_reach_outward(b: float, a: float, c: float) -> float:
    """Time a pair inside radius sigma (c < 0) takes to reach it moving apart.

    Used for a bridged pair reaching the rupture distance d_c. A pair at or just
    past sigma (c >= 0) that separates gets 0; one that approaches there gets the
    time it takes to cross the well and come back.
    """
    if a == 0.0:
        return INF
    if c >= 0.0 and b > 0.0:
        return 0.0
    disc = max(b * b - a * c, 0.0)
    root = math.sqrt(disc)
    if b > 0.0:
        return -c / (b + root)
    return (root - b) / a
