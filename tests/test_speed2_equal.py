"""speed2's equal-output shortcuts give NumPy's very floats (fastmatch.line_map, match_stack's
cached plan, tracker._median, tracker._mean_u8)."""

import numpy as np
import pytest
import cv2

from handmimic.vision import fastmatch
from handmimic.vision.tracker import _mean_u8, _median


@pytest.mark.skipif(not fastmatch.HAVE_NUMBA, reason="needs numba")
def test_line_map_equals_numpy_map():
    rng = np.random.default_rng(3)
    for _ in range(300):
        c = rng.normal(size=2) * 50 + 30
        d = rng.normal(size=2)
        d /= np.linalg.norm(d)
        r = float(rng.uniform(2, 12))
        ts = np.arange(-0.5 * r, 3.0 * r + 0.5, 0.5)
        want = (c + ts[:, None] * d).astype(np.float32)[None]
        got = fastmatch.line_map(c, d, ts)
        assert got.dtype == np.float32 and got.shape == want.shape
        assert np.array_equal(got, want)


def test_match_stack_plan_follows_the_list():
    rng = np.random.default_rng(4)
    img = (rng.random((30, 34)) * 255).astype(np.float32)
    tpls = [(rng.random((7, 7)) * 255).astype(np.float32) for _ in range(3)]
    want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpls])
    for _ in range(2):  # the second call takes the cached plan
        assert np.allclose(fastmatch.match_stack(img, tpls), want, atol=1e-5)
    tpls[1] = (rng.random((7, 7)) * 255).astype(np.float32)  # the same list, another template
    want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpls])
    assert np.allclose(fastmatch.match_stack(img, tpls), want, atol=1e-5)
    flat = tpls[:1] + [np.full((7, 7), 5.0, np.float32)]  # a flat template: cv2's own path
    want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in flat])
    assert np.array_equal(fastmatch.match_stack(img, flat), want)


def test_median_and_mean_equal_numpy():
    rng = np.random.default_rng(5)
    for i in range(3000):
        xs = [float(x) for x in rng.normal(size=int(rng.integers(1, 7))) * 10.0 ** int(rng.integers(-3, 3))]
        a, b = float(np.median(xs)), _median(xs)
        assert a == b and np.signbit(a) == np.signbit(b)
    assert np.isnan(_median([1.0, float("nan"), 2.0]))
    for _ in range(500):
        m = rng.integers(0, 256, size=(int(rng.integers(1, 9)), int(rng.integers(1, 9)))).astype(np.uint8)
        assert _mean_u8(m) == float(m.mean())
        assert _mean_u8(m > 100) == float((m > 100).mean())  # (not uint8: NumPy's own)


def test_frame_scope_saturation_repeats_equal_and_isolated():
    from handmimic.vision import segment as S
    rng = np.random.default_rng(6)
    img = rng.integers(0, 256, size=(60, 80, 3)).astype(np.uint8)
    rois = [(0, 0, 30, 20), (-5, 10, 40, 70), (50, 30, 80, 60), (0, 0, 30, 20), (-5, 10, 40, 70)]
    want = [S._saturation(img, r, 25.5) for r in rois]
    with S.frame_scope(img):
        got = [S._saturation(img, r, 25.5) for r in rois]
        got[0] += 7.0  # a caller writing into its crop changes no later answer
        again = S._saturation(img, rois[0], 25.5)
        other = img.copy()  # another frame object: not served from this frame's crops
        other[:] = 0
        assert np.array_equal(S._saturation(other, rois[0], 25.5), S._saturation(other.copy(), rois[0], 25.5))
        assert not np.array_equal(S._saturation(other, rois[0], 25.5), want[0])
    for w, g in zip(want[1:], got[1:]):
        assert g.dtype == np.float32 and np.array_equal(w, g)
    assert np.array_equal(again, want[0])
    assert getattr(S._FRAME, "v", None) is None  # the scope is closed
