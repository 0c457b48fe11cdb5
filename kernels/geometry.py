"""Geometry on the device: the minimum image of the MD kernels.

The host side's geometry (minimum image, wrapping, walls) is `wetmd.box.Box`; this is
the same fold, x - L round(x / L) on the periodic axes, for Warp code.
"""

import warp as wp


def minimum_image_func(T, V, PERIODIC_Z: bool):
    """The `@wp.func` minimum_image(delta, length) for scalar `T`, vector `V` and the boundaries."""

    @wp.func
    def minimum_image(delta: V, length: T):
        out = delta
        out[0] = delta[0] - length * wp.round(delta[0] / length)
        out[1] = delta[1] - length * wp.round(delta[1] / length)
        if wp.static(PERIODIC_Z):
            out[2] = delta[2] - length * wp.round(delta[2] / length)
        return out

    return minimum_image
