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


def test_nearest_image_is_minimum_image_per_displacement():
    """The scalar fold the event-driven engine uses per event agrees with the array form,
    far images and both boundary conditions included."""
    rng = np.random.default_rng(3)
    for periodic_z in (False, True):
        box = Box(7.5, periodic_z)
        deltas = rng.uniform(-30.0, 30.0, size=(200, 3))
        folded = np.array([box.nearest_image(*d) for d in deltas])
        np.testing.assert_allclose(folded, box.minimum_image(deltas), atol=1e-12)
        assert np.all(np.abs(folded[:, :2]) <= 3.75 + 1e-12)
        assert np.all(np.abs(folded[:, 2]) <= 3.75 + 1e-12) == periodic_z
