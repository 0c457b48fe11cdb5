"""Geometry on the device: the minimum image of the MD kernels, and the neighbour slot
that carries it.

The host side's geometry (minimum image, wrapping, walls) is `wetmd.box.Box`; the fold
here is the same, x - L round(x / L) on the periodic axes, for Warp code.

Positions are wrapped into the box only at a list rebuild (`wetmd.kernels.neighbors`),
so between rebuilds a pair's periodic image does not change. The list build folds each
pair once and keeps the image it took in the pair's slot, above the partner's index
(`pack_slot`); the force kernel adds it back (`slot_displacement`): no fold per pair
and step.

The slot constants are importable without Warp (`wetmd.md.model` checks N against them).
"""

from typing import NamedTuple

INDEX_BITS = 26
"""Low bits of a neighbour slot: the partner's index; above them, two bits per axis say
whether the pair's displacement takes +L (1) or -L (2) on that axis."""
INDEX_MASK = (1 << INDEX_BITS) - 1
MAX_PARTICLES = INDEX_MASK + 1
"""Particles an MD engine holds at most (the slot's index bits)."""


class Geometry(NamedTuple):
    """The geometry's `@wp.func`s of one precision and boundary."""

    minimum_image: object  # (delta, L) -> the minimum-image displacement
    pack_slot: object  # (j, delta, L) -> the neighbour slot of partner j with the pair's image
    slot_displacement: object  # (slot, x, xi, L) -> x_j - x_i as of the last rebuild


def geometry_funcs(T, V, PERIODIC_Z: bool) -> Geometry:
    """The `Geometry` for scalar `T`, vector `V` and the boundaries."""
    import warp as wp

    @wp.func
    def fold(component: T, length: T):
        """component - L round(component / L) for |component| < 3L/2, without the division
        and the call to round: the same value, bit for bit (round half away from zero)."""
        half = T(0.5) * length
        if component >= half:
            return component - length
        if component <= -half:
            return component + length
        return component

    @wp.func
    def minimum_image(delta: V, length: T):
        out = delta
        out[0] = fold(delta[0], length)
        out[1] = fold(delta[1], length)
        if wp.static(PERIODIC_Z):
            out[2] = fold(delta[2], length)
        return out

    @wp.func
    def image_code(component: T, length: T):
        """The fold of `component` as a code: 0 none, 1 +L, 2 -L."""
        half = T(0.5) * length
        if component >= half:
            return 2
        if component <= -half:
            return 1
        return 0

    @wp.func
    def pack_slot(j: int, delta: V, length: T):
        """Neighbour slot of partner j at raw displacement `delta` = x_j - x_i: j with the
        image `minimum_image` gives `delta`."""
        code = image_code(delta[0], length) | (image_code(delta[1], length) << 2)
        if wp.static(PERIODIC_Z):
            code = code | (image_code(delta[2], length) << 4)
        return j | (code << INDEX_BITS)

    @wp.func
    def shifted(component: T, code: int, length: T):
        if code == 1:
            return component + length
        if code == 2:
            return component - length
        return component

    @wp.func
    def slot_displacement(slot: int, x: wp.array(dtype=V), xi: V, length: T):
        """The minimum-image displacement x_j - x_i of the pair in `slot` (with i's
        position `xi`) as of the last rebuild: the same value, bit for bit, as the fold
        of the raw displacement there. Most slots carry no image: one test."""
        j = slot & INDEX_MASK
        delta = x[j] - xi
        if slot != j:
            code = (slot >> INDEX_BITS) & 63
            delta[0] = shifted(delta[0], code & 3, length)
            delta[1] = shifted(delta[1], (code >> 2) & 3, length)
            delta[2] = shifted(delta[2], (code >> 4) & 3, length)
        return delta

    return Geometry(minimum_image, pack_slot, slot_displacement)
