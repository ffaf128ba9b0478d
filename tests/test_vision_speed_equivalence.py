"""The fast paths of the §3.2 extraction give the very results of the reference code.

Speed work (benchmarks/bench_extract.py) batched the peak search of all
template responses into one labelling and trimmed the edge profiles' Python
calls; these tests hold them to the reference, bit for bit where the
arithmetic is the same: the old per-response loop (``response_peaks``), the
old edge-profile code (copied here), and whole tracker runs on a constructed
moving hand with the reference path selected.
"""

import math

import cv2
import numpy as np
import pytest

from handmimic.vision import extract as ex
from handmimic.vision.constructed import hand_image
from handmimic.vision.extract import response_peaks, stack_peaks
from handmimic.vision.tracker import POINTS, FingertipTracker


# ---- the reference edge-profile code, as it was before the speed work ------------------------
def _ref_sample(img, pts):
    mx = np.ascontiguousarray(pts[:, 0], np.float32).reshape(1, -1)
    my = np.ascontiguousarray(pts[:, 1], np.float32).reshape(1, -1)
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]


def _ref_falling_edge(f, ts, i0, min_contrast=6.0):
    seg = f[i0:]
    if seg.size < 3:
        return None
    fg = float(seg[0])
    j_min = int(np.argmin(seg))
    bg = float(seg[j_min])
    if fg - bg < min_contrast or j_min < 1:
        return None
    g = np.diff(seg[: j_min + 1])
    k = int(np.argmin(g))
    off = 0.0
    if 0 < k < len(g) - 1:
        a, b, c = g[k - 1], g[k], g[k + 1]
        den = a - 2 * b + c
        if den > 0:
            off = float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    step = float(ts[1] - ts[0])
    return float(ts[i0] + (k + 0.5 + off) * step)


def _ref_outer_edge(img, c, d, r, step=0.5, min_contrast=6.0):
    ts = np.arange(-0.5 * r, 3.0 * r + step, step)
    f = _ref_sample(img, c[None, :] + ts[:, None] * d[None, :])
    inner = ts <= 0.5 * r
    i0 = int(np.argmax(np.where(inner, f, -1e9)))
    return _ref_falling_edge(f, ts, i0, min_contrast)


def _ref_side_edges(img, c, n, r, step=0.5, min_contrast=6.0):
    ts = np.arange(-2.5 * r, 2.5 * r + step, step)
    f = _ref_sample(img, c[None, :] + ts[:, None] * n[None, :])
    ic = int(np.argmin(np.abs(ts)))
    w = int(0.4 * r / step)
    lo = max(0, ic - w)
    i_max = lo + int(np.argmax(f[lo: ic + w + 1]))
    right = _ref_falling_edge(f, ts, i_max, min_contrast)
    left = _ref_falling_edge(f[::-1], -ts[::-1], len(f) - 1 - i_max, min_contrast)
    if right is None or left is None:
        return None
    return -left, right


def test_edge_profiles_equal_the_reference_bit_for_bit():
    rng = np.random.default_rng(0)
    found = 0
    for it in range(400):
        img = cv2.GaussianBlur((rng.random((60, 60)) * 255).astype(np.float32), (0, 0), float(rng.uniform(0.6, 3)))
        if it % 2:
            img[:, :30] += 80  # a step: real edges
        c = rng.uniform(15, 45, 2)
        a = rng.uniform(0, 2 * math.pi)
        d = np.array([math.cos(a), math.sin(a)])
        r = float(rng.uniform(4, 14))
        for mc in (0.5, 6.0):
            assert ex._outer_edge(img, c, d, r, min_contrast=mc) == _ref_outer_edge(img, c, d, r, min_contrast=mc)
            got = ex._side_edges(img, c, d, r, min_contrast=mc)
            assert got == _ref_side_edges(img, c, d, r, min_contrast=mc)
            found += got is not None
    assert found > 50  # the edges were found often enough to compare real values


def test_stack_peaks_equal_the_per_response_loop():
    rng = np.random.default_rng(1)
    nonempty = 0
    for it in range(600):
        T = int(rng.integers(1, 9))
        h, w = (int(x) for x in rng.integers(1, 20, 2))
        R = rng.uniform(-1, 1, (T * h, w)).astype(np.float32)
        R = cv2.GaussianBlur(R, (0, 0), float(rng.uniform(0.3, 2))).reshape(T, h, w) * float(rng.uniform(0.5, 3))
        R = np.clip(R, -1, 1).astype(np.float32)
        if it % 5 == 0:
            R = np.round(R * 8) / 8  # equal maxima: the tie order must match too
        ms, rel, k = float(rng.uniform(0, 0.5)), float(rng.uniform(0.5, 0.9)), int(rng.integers(1, 4))
        want = [(x, y, s, t) for t in range(T) for x, y, s in response_peaks(R[t], ms, rel, k)]
        assert stack_peaks(np.ascontiguousarray(R), ms, rel, k) == want
        nonempty += bool(want)
    assert nonempty > 300


def _frames(n=24):
    rng = np.random.default_rng(3)
    out = []
    for k in range(n):
        # moving, turning, one finger flexing and stretching: windows, folds, coasting
        flex = {"index": 0.5 * (1 - math.cos(2 * math.pi * k / n)), "ring": 0.3 * (k > n // 2)}
        img, _ = hand_image(palm=(300 + 3.0 * k, 300 - 1.5 * k), angle_deg=0.5 * k, flex=flex, noise=4.0, rng=rng)
        out.append(img)
    return out


@pytest.mark.parametrize("method", ["refined", "paper"])
def test_tracker_points_equal_with_the_reference_paths(method, monkeypatch):
    from handmimic.vision.config import TrackerConfig

    frames = _frames()
    fast, ref = FingertipTracker(TrackerConfig(method=method)), FingertipTracker(TrackerConfig(method=method))
    tracked = 0
    for img in frames:
        a = fast.update(img)
        if ref.extractor is not None:
            ref.extractor.batched = False
        b = ref.update(img)
        if ref.extractor is not None:
            ref.extractor.batched = False
        assert a.state == b.state
        for k in POINTS:
            assert (a.points[k] is None) == (b.points[k] is None), k
            if a.points[k] is not None:
                assert a.points[k] == pytest.approx(b.points[k], abs=1e-9), k
        tracked += a.state == "tracking"
    assert tracked >= len(frames) - 2


def _ref_dark_mask(g, thr, polarity):
    if polarity is not None and polarity < 0:
        return ((g < thr) * 255).astype(np.uint8)
    return ((g > thr) * 255).astype(np.uint8)


def test_hand_mask_thresholds_equal_the_comparisons():
    from handmimic.vision.segment import Background, hand_mask

    rng = np.random.default_rng(2)
    g = rng.integers(0, 256, (37, 41)).astype(np.uint8)
    bgr = cv2.cvtColor(g, cv2.COLOR_GRAY2BGR)
    # fractional, whole, out-of-range and edge thresholds
    for thr in [-3.0, 0.0, 0.5, 17.0, 99.99, 100.0, 100.01, 254.5, 255.0, 260.0]:
        for pol in (None, 1, -1):
            for img in (g, bgr):
                for roi in (None, (3, 4, 30, 33)):
                    got = hand_mask(img, Background("dark", thr), roi, pol)
                    x0, y0, x1, y1 = roi or (0, 0, 41, 37)
                    want = _ref_dark_mask(g[y0:y1, x0:x1], thr, pol)
                    assert got.dtype == np.uint8 and np.array_equal(got, want), (thr, pol, roi)


def test_rim_responses_equal_matchtemplate_and_give_the_same_rim_tips():
    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.extract import Extractor

    rng = np.random.default_rng(4)
    ex = Extractor(TrackerConfig(), 10.0)
    half, bank = ex.rim_bank()
    compared = 0
    for k in range(6):
        # a bright palm with a few dark rims of tip size on it (the thumb's cap over the palm)
        img = np.full((90 + 7 * k, 96), 170.0, np.float32)
        for _ in range(3):
            c = tuple(int(x) for x in rng.uniform(20, 70, 2))
            cv2.circle(img, c, 10, 120.0, 2)
        img = np.clip(img + rng.normal(0, 2.0, img.shape), 0, 255).astype(np.uint8)
        crop = img
        g = cv2.GaussianBlur(crop.astype(np.float32), (0, 0), 1.0)
        bh = cv2.morphologyEx(g, cv2.MORPH_BLACKHAT, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7)))
        want = np.stack([cv2.matchTemplate(bh, t, cv2.TM_CCOEFF_NORMED) for _, t in bank])
        got = ex._rim_responses(bh)
        assert got.shape == want.shape and got.dtype == np.float32
        assert np.abs(got - want).max() < 1e-4
        a = ex.rim_tips(crop, (5, 7), batched=True)  # the FFT responses
        b = ex.rim_tips(crop, (5, 7), batched=False)  # one cv2.matchTemplate per half-ring
        assert not ex.rim_fft  # the default (speed: see Extractor.__init__)
        c = ex.rim_tips(crop, (5, 7))
        assert len(c) == len(b) and all(np.array_equal(p.uv, q.uv) for p, q in zip(c, b))
        assert len(a) == len(b) and len(a) > 0
        for p, q in zip(a, b):
            assert np.abs(p.uv - q.uv).max() < 1e-3 and np.array_equal(p.direction, q.direction)
        compared += len(a)
    assert compared >= 6


def test_masked_percentile_and_fill_outside_equal_numpy():
    from handmimic.vision.segment import fill_outside, masked_percentile

    rng = np.random.default_rng(5)
    for it in range(1500):
        h, w = (int(x) for x in rng.integers(1, 30, 2))
        kind = it % 3
        if kind == 0:
            img = rng.integers(0, 256, (h, w)).astype(np.uint8)
        elif kind == 1:
            img = rng.integers(100, 104, (h, w)).astype(np.uint8)  # many equal values
        else:
            img = np.full((h, w), int(rng.integers(0, 256)), np.uint8)
        m = rng.random((h, w)) < rng.uniform(0.02, 1.0)
        m.flat[0] = True
        for q in (90, 10, 50, 0, 100, 37.5):
            assert masked_percentile(img, m, q) == np.percentile(img[m], q)
        want = np.where(m, img, np.uint8(np.percentile(img[m], 90))).astype(np.uint8)
        got = fill_outside(img, m, 90)
        assert got.dtype == np.uint8 and np.array_equal(got, want)
        assert np.array_equal(fill_outside(img, (m * 255).astype(np.uint8), 90), want)
    with pytest.raises(ValueError):
        masked_percentile(img, np.zeros_like(m), 90)


def _ref_group_peaks(peaks, dist):
    groups, seeds = [], []
    for p in sorted(peaks, key=lambda p: -p.score):
        best, bd = -1, dist
        for gi, (su, sv) in enumerate(seeds):
            d = math.hypot(p.u - su, p.v - sv)
            if d < bd and all(q.template != p.template for q in groups[gi]):
                best, bd = gi, d
        if best < 0:
            groups.append([p])
            seeds.append((p.u, p.v))
        else:
            groups[best].append(p)
    groups.sort(key=lambda g: (-len(g), -sum(q.score for q in g)))
    return groups


def test_group_peaks_equal_the_reference():
    from handmimic.vision.extract import Peak, group_peaks

    rng = np.random.default_rng(6)
    for _ in range(500):
        n = int(rng.integers(0, 16))
        peaks = [Peak(float(rng.uniform(0, 30)), float(rng.uniform(0, 30)), float(np.round(rng.uniform(0.3, 1), 2)),
                      int(rng.integers(0, 5))) for _ in range(n)]
        got, want = group_peaks(peaks, 6.0), _ref_group_peaks(peaks, 6.0)
        assert [[id(p) for p in g] for g in got] == [[id(p) for p in g] for g in want]


# ---- the open-hand search on the component's box (handinit.find_open_hand) ----------------------
def _ref_contour_peaks(cnt, c, rho, shape):
    """handinit._contour_peaks as it was: every contour point judged in a Python loop."""
    d = np.hypot(cnt[:, 0] - c[0], cnt[:, 1] - c[1])
    n = len(d)
    k = max(3, int(rho * 0.15))
    ker = np.ones(2 * k + 1) / (2 * k + 1)
    ds = np.convolve(np.concatenate([d[-k:], d, d[:k]]), ker, mode="valid")
    L = max(5, int(rho * 1.2))
    h, w = shape
    out = []
    ext = np.concatenate([ds[-L:], ds, ds[:L]])
    for i in range(n):
        seg = ext[i: i + 2 * L + 1]
        if ds[i] < seg.max() or ds[i] < 1.25 * rho:
            continue
        if out and i - out[-1] < L:
            continue
        prom = ds[i] - max(seg[:L].min(), seg[L + 1:].min())
        if prom < 0.45 * rho:
            continue
        x, y = cnt[i]
        if x <= 2 or y <= 2 or x >= w - 3 or y >= h - 3:
            continue
        out.append(i)
    return out


def test_contour_peaks_equal_the_per_point_loop():
    from handmimic.vision.handinit import _contour_peaks

    rng = np.random.default_rng(5)
    compared = 0
    for it in range(60):
        n = int(rng.integers(8, 900))
        a = np.linspace(0, 2 * np.pi, n, endpoint=False)
        rad = 60 + 40 * np.maximum(0, np.sin(5 * a + rng.uniform(0, 6))) ** 3 + rng.normal(0, 1, n)
        if it % 4 == 0:
            rad = np.round(rad / 4) * 4  # plateaus: equal maxima
        cnt = np.stack([300 + rad * np.cos(a), 240 + rad * np.sin(a)], axis=1)
        rho = float(rng.uniform(3, 60))
        got = _contour_peaks(cnt, np.array([300.0, 240.0]), rho, (480, 640))
        assert got == _ref_contour_peaks(cnt, np.array([300.0, 240.0]), rho, (480, 640))
        compared += len(got)
    assert compared > 50


def test_open_hand_on_the_component_box_equals_the_whole_frame(monkeypatch):
    """find_open_hand labels the foreground's bounding box and measures the hand on its
    component's box: the very OpenHand of the whole frame (the boxes made the whole frame, by a
    boundingRect that returns it, is the code as it was), hands touching the border too."""
    from handmimic.vision import handinit
    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.segment import classify_background

    cfg = TrackerConfig()
    rng = np.random.default_rng(6)
    found = 0
    real_box = cv2.boundingRect
    for palm, ang in [((320, 300), 0.0), ((100, 330), 12.0), ((560, 250), -15.0), ((320, 440), 5.0), ((320, 120), 180.0)]:
        img, _ = hand_image(palm=palm, angle_deg=ang, noise=3.0, rng=rng)
        bg = classify_background(img)
        got = handinit.find_open_hand(img, bg, cfg)
        monkeypatch.setattr(cv2, "boundingRect", lambda m: (0, 0, m.shape[1], m.shape[0]))
        want = handinit.find_open_hand(img, bg, cfg)
        monkeypatch.setattr(cv2, "boundingRect", real_box)
        assert (got is None) == (want is None), palm
        if got is None:
            continue
        found += 1
        assert got.radius == want.radius and got.palm_radius == want.palm_radius and got.contrast == want.contrast
        assert np.array_equal(got.palm_centre, want.palm_centre) and np.array_equal(got.wrist, want.wrist)
        for k in got.tips:
            assert np.array_equal(got.tips[k], want.tips[k]) and np.array_equal(got.directions[k], want.directions[k])
    assert found >= 3
