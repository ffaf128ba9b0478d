"""vision/fastgroup.py: extract_crop's peak positions, grouping and group filter compiled give the
same groups (the same Peaks, in the same order) as extract.group_peaks and the filter, and a near
tie between two distances falls back (None)."""

import numpy as np
import pytest

from handmimic._numba import HAVE_NUMBA
from handmimic.vision import extract, fastgroup

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba")


def _reference(rows, origin, half, sx, sy, dist, min_size, maxc):
    x0, y0 = origin
    peaks = [extract.Peak(x0 + (x + half + 0.5) / sx - 0.5, y0 + (y + half + 0.5) / sy - 0.5, sc, int(t))
             for x, y, sc, t in rows.tolist()]
    groups = extract.group_peaks(peaks, dist)
    groups = [g for g in groups if len(g) >= min_size and any(p.template > 0 for p in g)]
    return groups[:maxc]


@pytest.mark.parametrize("seed", range(40))
def test_groups_equal_group_peaks(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 70))
    w = float(rng.uniform(10, 80))
    rows = np.column_stack([rng.uniform(0, w, n), rng.uniform(0, w, n),
                            np.round(rng.uniform(0.3, 1.0, n), int(rng.integers(1, 4))),  # (equal scores: the sort's ties)
                            rng.integers(0, 9, n)]).astype(float)
    args = ((int(rng.integers(0, 400)), int(rng.integers(0, 300))), int(rng.integers(3, 12)),
            float(rng.uniform(0.4, 1.0)), float(rng.uniform(0.4, 1.0)), float(rng.uniform(2, 15)),
            int(rng.integers(1, 4)), int(rng.integers(1, 5)))
    got = fastgroup.groups(rows, *args, extract.Peak)
    want = _reference(rows, *args)
    assert got is not None
    assert got == want  # (Peak is a dataclass: field by field, floats exact)


def test_a_near_tie_falls_back():
    # the second peak exactly between two seeds of other templates: equal distances decide nothing here,
    # but a peak at exactly ``dist`` from a seed is a tie the two hypots may order differently
    rows = np.array([[0.0, 0.0, 0.9, 1.0], [3.0, 4.0, 0.8, 2.0]])
    assert fastgroup.groups(rows, (0, 0), 0, 1.0, 1.0, 5.0, 1, 3, extract.Peak) is None
    assert fastgroup.groups(rows, (0, 0), 0, 1.0, 1.0, 5.5, 1, 3, extract.Peak) == _reference(
        rows, (0, 0), 0, 1.0, 1.0, 5.5, 1, 3)
