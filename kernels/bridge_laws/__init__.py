"""The MD's bridge force laws, one module each, and the registry every other place reads
(the scene's allowed values, the kernels, the docs' table, the tests).

A law module holds, for a profile f(r) of the attraction between the formation distance
r_f and the rupture distance r_r (`wetmd.kernels.laws` builds U_b and the constants on
it): ``NAME``; ``SUMMARY`` (a line for the docs' table); ``USES_WIDTH`` (whether the
shell width w shapes it); ``FLAT`` (whether it is force-free from d to r_r - w, the part
the force kernel skips on r^2); ``JUMPS`` (whether its force jumps where a bridge forms or
ruptures, or at r_f: the force kernel then lists the step's crossings, whose work the
step corrects); ``STEPS_PER_CONTACT`` (its default step, dt = t_c / that, where its
two-body error stays within 3e-4 dE at the default d_c); ``STEEP_STEPS`` (None, or the
steps in which the default step crosses `steep_length` at the impact speed, where its
error grows with (v dt / steep_length)^2: the shorter bridges' step); ``profile(r, r_r, w, theta)`` and ``cumulative(r, r_r, w,
theta)`` in plain Python for d <= r <= r_r, theta the contact angle [rad] (the reference
the tests hold the kernels to); ``steep_length(r_r, r_f, w, theta)``, the shortest
length over which its force changes (None: no force), which the adaptive core keeps
resolved; ``launch_constants(r_r, theta)``, its two constants derived
from the scene (``p.law_length``, ``p.law_scale`` at launch); and ``warp_functions(T, P, D)``, the same two functions in
Warp, imported only where the kernels are built. Adding a law is one new module here and its
name in `LAWS`.
"""

from . import constant, rabinovich, shell, well, willett

REGISTRY = {law.NAME: law for law in (well, shell, constant, willett, rabinovich)}
"""Name -> law module, the default first."""
LAWS = tuple(REGISTRY)


def law(name: str):
    """The law module of `name`, or a ValueError that lists the laws."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"md.force_law = {name!r}: allowed are {', '.join(map(repr, LAWS))}") from None
