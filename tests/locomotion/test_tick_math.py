"""The walker's scalar small-vector helpers against the numpy calls they replace."""

import numpy as np

from calfarm_kin.locomotion.tick_math import cross3


def test_cross3_is_np_cross_bit_for_bit():
    rng = np.random.default_rng(2)
    for _ in range(5000):
        a, b = rng.normal(0.0, 10.0, 3), rng.normal(0.0, 1.0, 3) * 10.0 ** rng.integers(-8, 8)
        assert np.array_equal(cross3(a, b), np.cross(a, b))
    assert np.array_equal(cross3(np.zeros(3), np.ones(3)), np.zeros(3))
