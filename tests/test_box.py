"""Box geometry: minimum image and wrapping."""

import numpy as np

from wetmd.box import Box


def test_minimum_image_periodic_xy_only():
    box = Box(10.0, periodic_z=False)
    np.testing.assert_allclose(box.minimum_image([9.0, -9.0, 9.0]), [-1.0, 1.0, 9.0])
    np.testing.assert_allclose(Box(10.0, True).minimum_image([9.0, -9.0, 9.0]), [-1.0, 1.0, -1.0])


def test_wrap_counts_images():
    box = Box(10.0, periodic_z=True)
    x, images = box.wrap(np.array([[12.0, -1.0, 25.0]]))
    np.testing.assert_allclose(x, [[2.0, 9.0, 5.0]])
    assert images.tolist() == [[1, -1, 2]]
    np.testing.assert_allclose(x + images * 10.0, [[12.0, -1.0, 25.0]])
