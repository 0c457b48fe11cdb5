"""Geometry on the device: the minimum image of the MD kernels.

The host side's geometry (minimum image, wrapping, walls) is `wetmd.box.Box`; this is
the same fold, x - L round(x / L) on the periodic axes, for Warp code.
"""

import warp as wp


def minimum_image_func(T, V, PERIODIC_Z: bool):
    """The `@wp.func` minimum_image(delta, length) for scalar `T`, vector `V` and the boundaries."""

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

    return minimum_image
