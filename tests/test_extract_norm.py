"""extract._norm: the same float as NumPy's 2-norm, without its call overhead."""

import numpy as np

from handmimic.vision import extract


def test_norm_is_numpys():
    rng = np.random.default_rng(12)
    for _ in range(20000):
        v = rng.normal(size=2) * 10.0 ** rng.integers(-8, 8)
        assert extract._norm(v) == float(np.linalg.norm(v))
    for v in (np.zeros(2), np.array([np.inf, 1.0]), np.array([3.0, -4.0]), np.array([1e-300, 1e-300]),
              np.array([1.5, 2.5], np.float32), np.ones((2, 2))):
        assert extract._norm(v) == float(np.linalg.norm(v))
    assert np.isnan(extract._norm(np.array([np.nan, 1.0])))
