"""Session 14's equal-output speed-ups give the very floats of the code they replace."""

import math

import cv2
import numpy as np
import pytest

from handmimic.vision import extract as ex
from handmimic.vision import fastmatch

pytestmark = pytest.mark.skipif(not fastmatch.enabled(), reason="needs numba")


def _cv2_samples(img, c, d, ts):
    m = (c + ts[:, None] * d).astype(np.float32)[None]
    return cv2.remap(img, m, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]


def test_line_samples_equal_cv2_remap():
    """fastmatch._line_samples is cv2.remap's bilinear float32 sampling bit for bit, on short lines
    inside, across and beyond the borders of random blurred images."""
    rng = np.random.default_rng(14)
    n_bad = n_all = 0
    for _ in range(3000):
        h, w = (int(v) for v in rng.integers(6, 90, 2))
        img = cv2.GaussianBlur((rng.random((h, w)) * 255).astype(np.float32), (0, 0), float(rng.uniform(0.6, 2.0)))
        c = rng.uniform(-5, 1, 2) + rng.random(2) * [w + 8, h + 8]
        d = rng.normal(size=2)
        d /= np.linalg.norm(d)
        ts = np.arange(int(rng.integers(3, 80))) * 0.5 - rng.random() * 12
        want = _cv2_samples(img, c, d, ts)
        got = fastmatch._line_samples(img, float(c[0]), float(c[1]), float(d[0]), float(d[1]), ts)
        n_bad += int(np.count_nonzero(want != got))
        n_all += ts.size
    assert n_all > 50000 and n_bad == 0


def test_fused_edges_equal_sampled_path():
    """_outer_edge / _side_edges with the fused kernels give the same answers as the cv2.remap path,
    on a rendered-looking finger end (a blurred bright disc and bar) from many points and directions."""
    img = np.zeros((60, 60), np.float32)
    cv2.circle(img, (30, 25), 8, 180.0, -1)
    cv2.rectangle(img, (22, 25), (38, 59), 180.0, -1)
    img = cv2.GaussianBlur(img + np.random.default_rng(3).normal(0, 3, img.shape).astype(np.float32), (0, 0), 1.2)
    rng = np.random.default_rng(4)
    n_found = 0
    for _ in range(600):
        c = np.array([30.0, 35.0]) + rng.normal(0, 4, 2)
        a = rng.uniform(0, 2 * math.pi)
        d = np.array([math.cos(a), math.sin(a)])
        r = float(rng.uniform(5, 10))
        fastmatch._FUSED[0] = True
        got = (ex._outer_edge(img, c, d, r), ex._side_edges(img, c, d, r))
        fastmatch._FUSED[0] = False
        try:
            want = (ex._outer_edge(img, c, d, r), ex._side_edges(img, c, d, r))
        finally:
            fastmatch._FUSED[0] = True
        assert got == want
        n_found += got[0] is not None
    assert n_found > 100  # (the edges were found, not only None == None)


def test_fused_ok_refuses_other_inputs():
    img = np.zeros((8, 8), np.float32)
    assert fastmatch.fused_ok(img, np.array([1.0, 2.0]), np.array([1.0, 0.0]))
    assert not fastmatch.fused_ok(img.astype(np.float64), np.array([1.0, 2.0]), np.array([1.0, 0.0]))
    assert not fastmatch.fused_ok(img, np.array([np.nan, 2.0]), np.array([1.0, 0.0]))
    assert not fastmatch.fused_ok(img[None], np.array([1.0, 2.0]), np.array([1.0, 0.0]))
    assert not fastmatch.fused_ok(img, np.array([np.inf, 2.0]), np.array([1.0, 0.0]))
    assert not fastmatch.fused_ok(img, np.array([1.0, 2.0]), np.array([np.nan, 0.0]))
    assert not fastmatch.fused_ok(img, np.array([3e6, 2.0]), np.array([1.0, 0.0]))


def _rim_scene(rng, h, w, r):
    img = np.full((h, w), 150, np.float32)
    for _ in range(int(rng.integers(2, 6))):  # caps and creases: dark outlines on a bright hand
        c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        cv2.circle(img, c, int(r), float(rng.uniform(60, 120)), 2)
        cv2.line(img, c, (int(rng.integers(0, w)), int(rng.integers(0, h))), float(rng.uniform(80, 130)), 1)
    img += rng.normal(0, 4, img.shape).astype(np.float32)
    return np.clip(cv2.GaussianBlur(img, (0, 0), 1.0), 0, 255).astype(np.uint8)


def test_rim_tips_greedy_kernel_equals_python_loop():
    """rim_tips without its rim test (cap_tips' call): fastmatch.greedy_peaks gives the very
    candidates of the minMaxLoc loop (uv, direction, score), masks and clips included."""
    from handmimic.vision.config import TrackerConfig

    rng = np.random.default_rng(7)
    n_cands = 0
    for trial in range(40):
        r = float(rng.uniform(6, 14))
        e = ex.Extractor(TrackerConfig(method="refined"), r)
        h, w = (int(v) for v in rng.integers(int(5 * r), int(14 * r), 2))
        crop = _rim_scene(rng, h, w, r)
        mask = None if trial % 3 == 0 else (crop > 100)
        k = int(rng.integers(1, 25))
        clip = float(rng.uniform(0, 30)) if trial % 2 else 0.0
        runs = []
        for on in (True, False):
            ex._GREEDY[0] = on
            try:
                runs.append(e.rim_tips(crop, (7, 11), 0.3, k, mask=mask, clip=clip, rim_test=False, batched=False))
            finally:
                ex._GREEDY[0] = True
        got, want = runs
        assert len(got) == len(want)
        for a, b in zip(got, want):
            assert a.uv.tolist() == b.uv.tolist() and a.direction.tolist() == b.direction.tolist()
            assert a.score == b.score and a.rim and b.rim
        n_cands += len(got)
    assert n_cands > 100


def test_normed_planes_equal_pixels_and_cv2():
    """match_stack's plane-ordered normalisation gives the old kernel's and cv2's very floats."""
    rng = np.random.default_rng(11)
    for trial in range(60):
        n = int(rng.integers(3, 38))
        H, W = (int(v) for v in rng.integers(n, n + 120, 2))
        img = cv2.GaussianBlur((rng.random((H, W)) * 200).astype(np.float32), (0, 0), 1.5)
        if trial % 4 == 0:
            img[: H // 2] = 17.0  # flat windows (the flat-window rule)
        tpls = [cv2.GaussianBlur(rng.random((n, n)).astype(np.float32), (0, 0), 1.0) for _ in range(int(rng.integers(1, 9)))]
        got = fastmatch.match_stack(img, tpls)
        fastmatch._PLANES[0] = False
        try:
            old = fastmatch.match_stack(img, tpls)
        finally:
            fastmatch._PLANES[0] = True
        want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpls])
        assert np.array_equal(got, old) and np.array_equal(got, want)


def test_ccorr_dft_equals_cv2_matchtemplate():
    """_ccorr_dft is cv2.matchTemplate's TM_CCORR bit for bit wherever it runs (a template over a
    quarter of the image's area, one DFT block), on random sizes and contents; elsewhere it declines."""
    rng = np.random.default_rng(21)
    ran = declined = 0
    for trial in range(400):
        n = int(rng.integers(3, 40))
        H = int(rng.integers(n, 2 * n + 8))
        W = int(rng.integers(n, 2 * n + 8))
        img = (rng.random((H, W)) * 255).astype(np.float32)
        if trial % 3 == 0:
            img = cv2.GaussianBlur(img, (0, 0), 1.5)
        tpls = [(rng.random((n, n)) * rng.uniform(0.1, 3)).astype(np.float32) for _ in range(int(rng.integers(1, 7)))]
        out = np.full((len(tpls), H - n + 1, W - n + 1), np.nan, np.float32)
        if fastmatch._ccorr_dft(img, tpls, out):
            want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCORR) for t in tpls])
            assert np.array_equal(out, want)
            ran += 1
        else:
            assert 4 * n * n <= H * W
            declined += 1
    assert ran > 150 and declined > 20
    # and through match_stack: the normalised responses equal cv2's TM_CCOEFF_NORMED
    img = cv2.GaussianBlur((rng.random((30, 30)) * 200).astype(np.float32), (0, 0), 1.0)
    tpls = [cv2.GaussianBlur(rng.random((19, 19)).astype(np.float32), (0, 0), 1.0) for _ in range(5)]
    want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpls])
    assert np.array_equal(fastmatch.match_stack(img, tpls), want)


def test_self_check_keeps_switches_on_here_and_turns_a_wrong_one_off(monkeypatch):
    """fastmatch.self_check leaves the speed-ups on where they are exact (this machine) and switches
    off one whose replayed arithmetic disagrees with cv2 (simulated: a sampler off by one ulp)."""
    fastmatch.self_check()
    assert fastmatch._FUSED[0] and fastmatch._DFT[0]
    real = fastmatch._line_samples

    def off(*a):
        f = real(*a)
        return np.nextafter(f, np.float32(np.inf))

    monkeypatch.setattr(fastmatch, "_line_samples", off)
    try:
        fastmatch.self_check()
        assert not fastmatch._FUSED[0] and fastmatch._DFT[0]
    finally:
        fastmatch._FUSED[0] = True
