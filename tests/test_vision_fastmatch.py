"""The compiled kernels of :mod:`handmimic.vision.fastmatch` give cv2's / the reference code's
results: TM_CCOEFF_NORMED stacks, the peak search, and whole tracker runs with them on and off
(tolerances across the two code paths: another machine's SIMD may round differently)."""

import cv2
import numpy as np
import pytest

from handmimic.vision import fastmatch
from handmimic.vision.config import TrackerConfig
from handmimic.vision.constructed import hand_image
from handmimic.vision.extract import Extractor, stack_peaks
from handmimic.vision.tracker import POINTS, FingertipTracker

needs_numba = pytest.mark.skipif(not fastmatch.HAVE_NUMBA, reason="numba not installed")


def _cv2_stack(img, templates):
    return np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in templates])


@needs_numba
def test_match_stack_equals_matchtemplate():
    rng = np.random.default_rng(0)
    ex = Extractor(TrackerConfig(), 9.0)
    banks = [[t.image for t in ex.bank(r)] for r in (4.0, 6.0)] + [[t for _, t in ex.rim_bank()[1]]]
    for it in range(40):
        bank = banks[it % len(banks)]
        n = bank[0].shape[0]
        h, w = (int(x) for x in rng.integers(n, n + 60, 2))
        img = rng.uniform(0, 255, (h, w)).astype(np.float32)
        if it % 4 == 1:
            img[: h // 2] = 37.0  # flat parts: OpenCV's flat-window rule
        if it % 4 == 2:
            img = cv2.GaussianBlur(img, (0, 0), 3.0)
        want = _cv2_stack(img, bank)
        got = fastmatch.match_stack(img, bank)
        assert got.shape == want.shape and got.dtype == np.float32
        assert np.abs(got - want).max() < 1e-5, it
        assert np.array_equal(got == 0, want == 0) or np.abs(got - want).max() < 1e-5
        out = np.empty_like(want)
        assert fastmatch.match_stack(img, bank, out) is out


def test_match_stack_without_the_kernels_is_cv2():
    rng = np.random.default_rng(1)
    bank = [t.image for t in Extractor(TrackerConfig(), 8.0).bank(6.0)]
    img = rng.uniform(0, 255, (40, 37)).astype(np.float32)
    fastmatch.use(False)
    try:
        assert not fastmatch.enabled()
        assert np.array_equal(fastmatch.match_stack(img, bank), _cv2_stack(img, bank))
    finally:
        fastmatch.use(True)


@needs_numba
def test_compiled_stack_peaks_equal_the_reference():
    rng = np.random.default_rng(2)
    for it in range(300):
        T = int(rng.integers(1, 6))
        h, w = (int(x) for x in rng.integers(1, 25, 2))
        r = rng.uniform(-0.5, 0.9, (T, h, w)).astype(np.float32)
        if it % 3 == 0:
            r = np.stack([cv2.GaussianBlur(x, (0, 0), 1.5) for x in r])  # a few broad regions
        if it % 5 == 0:
            r = np.round(r * 4) / 4  # ties: the first in raster order
        k = int(rng.integers(1, 4))
        want = stack_peaks(r, 0.3, 0.6, k)
        got = fastmatch.stack_peaks(r, 0.3, 0.6, k)
        assert len(got) == len(want), it
        for a, b in zip(got, want):
            assert a[3] == b[3] and isinstance(a[3], int)
            assert abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9 and abs(a[2] - b[2]) < 1e-9


@pytest.mark.parametrize("method", ["refined", "paper"])
def test_tracker_points_equal_with_and_without_the_kernels(method):
    rng = np.random.default_rng(3)
    frames = []
    for k in range(14):
        flex = {"index": min(0.6, 0.05 * k), "middle": min(0.5, 0.04 * k)}
        img, _ = hand_image(palm=(300 + 2.0 * k, 300 - 1.0 * k), angle_deg=0.4 * k, flex=flex, noise=3.0, rng=rng)
        frames.append(img)

    def run():
        tr = FingertipTracker(TrackerConfig(method=method))
        return [tr.update(f) for f in frames]

    on = run()
    fastmatch.use(False)
    try:
        off = run()
    finally:
        fastmatch.use(True)
    tracked = 0
    for a, b in zip(on, off):
        assert a.state == b.state
        for k in POINTS:
            assert (a.points[k] is None) == (b.points[k] is None)
            if a.points[k] is not None:
                assert np.abs(np.subtract(a.points[k], b.points[k])).max() < 1e-4
                tracked += 1
    assert tracked > 20


@needs_numba
def test_compiled_edge_profiles_equal_the_numpy_ones():
    from handmimic.vision import extract as ex

    rng = np.random.default_rng(5)
    n_found = 0
    for it in range(200):
        img = np.full((40, 44), 30.0, np.float32)
        cv2.circle(img, (int(rng.integers(14, 30)), int(rng.integers(14, 26))), int(rng.integers(5, 10)),
                   float(rng.uniform(60, 200)), -1)
        img = cv2.GaussianBlur(img + rng.normal(0, 2.0, img.shape).astype(np.float32), (0, 0), 1.2)
        c = rng.uniform(12, 30, 2)
        a = rng.uniform(0, 2 * np.pi)
        d = np.array([np.cos(a), np.sin(a)])
        r = float(rng.uniform(4, 9))
        got = [ex._outer_edge(img, c, d, r), ex._side_edges(img, c, d, r)]
        fastmatch.use(False)
        try:
            want = [ex._outer_edge(img, c, d, r), ex._side_edges(img, c, d, r)]
        finally:
            fastmatch.use(True)
        assert (got[0] is None) == (want[0] is None) and (got[1] is None) == (want[1] is None)
        if got[0] is not None:
            assert abs(got[0] - want[0]) < 1e-6
            n_found += 1
        if got[1] is not None:
            assert np.abs(np.subtract(got[1], want[1])).max() < 1e-6
    assert n_found > 50


@needs_numba
def test_compiled_percentiles_and_fill_equal_numpy():
    from handmimic.vision.segment import fill_outside, masked_percentile

    rng = np.random.default_rng(6)
    for it in range(3000):
        h, w = (int(x) for x in rng.integers(1, 60, 2))
        lo = int(rng.integers(0, 250))
        img = rng.integers(lo, 256, (h, w)).astype(np.uint8) if it % 3 else np.full((h, w), lo, np.uint8)
        m = rng.random((h, w)) < rng.uniform(0.02, 1.0)
        m.flat[int(rng.integers(0, h * w))] = True
        q = (90, 10, 50, 37.5)[it % 4]
        want = np.float32(np.percentile(img.astype(np.float32)[m], q))
        got = fastmatch.percentile_f32(img, m, q)
        assert type(got) is np.float32 and abs(float(got) - float(want)) < 1e-4
        ref = np.where(m, img, np.uint8(masked_percentile(img, m, q))).astype(np.uint8)
        out = fill_outside(img, m, q)
        assert out.dtype == np.uint8 and np.array_equal(out, ref)
    with pytest.raises(ValueError):
        fastmatch.fill_outside(np.zeros((3, 3), np.uint8), np.zeros((3, 3), bool), 90)
