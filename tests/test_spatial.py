"""The small vector helpers of pedspine.spatial against numpy's own cross product."""

import numpy as np

from pedspine.spatial import cross, wrenches


def test_cross_and_wrenches_match_numpy_cross():
    """Seeded random points and forces, batched and single: ``cross`` is ``np.cross`` and
    ``wrenches`` stacks the force over ``np.cross(p, f)`` (the moment about the origin)."""
    rng = np.random.default_rng(3)
    for shape in ((3,), (7, 3), (4, 5, 3)):
        p, f = rng.normal(size=shape), rng.normal(size=shape)
        assert np.allclose(cross(p, f), np.cross(p, f), rtol=0, atol=1e-15)
        w = wrenches(p, f)
        assert w.shape == (*shape[:-1], 6)
        assert np.array_equal(w[..., :3], f)
        assert np.allclose(w[..., 3:], np.cross(p, f), rtol=0, atol=1e-15)
