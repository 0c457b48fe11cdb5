"""The MD's bridge laws, one module each, and the registry every other place reads (the
scene's allowed values, the model, the kernels, the docs' table, the tests).

A law is a module that satisfies `BridgeLaw`; adding one is one module here, listed in
`REGISTRY`. Nothing outside this package compares a law by its name: the model, the
parameters and the kernels read its kind and traits. `wetmd.kernels.laws` builds the
bridge potential U_b on a law's profile and cumulative work.
"""

from functools import lru_cache
from typing import Protocol, runtime_checkable

from . import constant, rabinovich, shell, well, willett

FORCE = "force"
"""A law's kind: an attraction over the bridge, dU_b/dr, which the force kernel adds."""
EVENTS = "events"
"""A law's kind: no force; the square well's rule at d_c, events inside the step
(`wetmd.kernels.well_events`)."""
KINDS = (FORCE, EVENTS)


@runtime_checkable
class BridgeLaw(Protocol):
    """What a bridge law module declares. The law's profile f(r) is its attraction between
    the formation distance r_f and the rupture distance r_r; lengths [d], theta the contact
    angle [rad]."""

    NAME: str
    SUMMARY: str  # a line for the docs' table
    KIND: str  # FORCE or EVENTS
    USES_WIDTH: bool  # whether the shell width w shapes it
    FLAT: bool  # force-free from d to r_r - w (the part the force kernel skips on r^2)
    JUMPS: bool  # its force jumps where a bridge forms or ruptures, or at r_f: the step pays the crossings
    STEPS_PER_CONTACT: int  # its default step, dt = t_c / that (two-body error within 3e-4 dE)
    STEEP_STEPS: int | None  # None, or the steps in which the default step crosses `steep_length` at impact
    CONSTANTS: tuple  # the names of its launch constants, the fields of ``p.law`` in the kernels
    DEFAULT_SHELL_WIDTH: dict  # film -> w [d] without md.shell_width (at most (d_c - d) / 2)

    def distances(self, film: str, rupture_distance: float, shell_width: float,
                  md: dict) -> tuple[float, float, float]:
        """(r_f, r_r, w) for `film` at the scene's d_c and w (``md``: the scene's md section)."""

    def profile(self, r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
        """f(r) for d <= r <= r_r, plain Python (the reference the tests hold the kernels to)."""

    def cumulative(self, r: float, rupture_distance: float, shell_width: float, contact_angle: float) -> float:
        """Phi(r) = integral of f from d to r."""

    def steep_length(self, rupture_distance: float, formation_distance: float, shell_width: float,
                     contact_angle: float) -> float | None:
        """The shortest length over which its force changes, which the adaptive core keeps
        resolved (None: no force)."""

    def launch_constants(self, rupture_distance: float, contact_angle: float) -> dict:
        """Its `CONSTANTS` by name, derived from the scene."""

    def warp_functions(self, T, P, D: float):
        """(profile, cumulative) as Warp functions of (r, p), imported only where kernels are built."""


REGISTRY = {law.NAME: law for law in (well, shell, constant, willett, rabinovich)}
"""Name -> law module, the default first."""
LAWS = tuple(REGISTRY)
NO_BRIDGES = REGISTRY[LAWS[0]]
"""The stand-in a dry gas compiles: its bridge functions are built and never called."""


def law(name: str):
    """The law module of `name`, or a ValueError that lists the laws."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"md.force_law = {name!r}: allowed are {', '.join(map(repr, LAWS))}") from None


def compiled_law(features):
    """The law a feature set's kernels are built with: its own in a wet gas, `NO_BRIDGES` in
    a dry one."""
    return law(features.law) if features.wet else NO_BRIDGES


def has_events(features) -> bool:
    """Whether a feature set's law acts by events at d_c (a wet gas with an EVENTS law)."""
    return features.wet and law(features.law).KIND == EVENTS


@lru_cache(maxsize=None)
def constants_struct(name: str, precision: str):
    """The `@wp.struct` of law `name`'s launch constants in `precision` (``p.law``)."""
    import warp as wp

    T = wp.float64 if precision == "float64" else wp.float32
    fields = law(name).CONSTANTS
    title = name.capitalize() + "Constants" + ("64" if precision == "float64" else "32")
    return wp.struct(type(title, (), {"__annotations__": {field: T for field in fields}, "__module__": __name__,
                                      "__qualname__": title}))
