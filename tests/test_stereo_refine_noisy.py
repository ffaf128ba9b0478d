"""StereoConfig.refine_noisy_score: on a noisy frame (frame_noise above refine_noisy_sigma) the refinement
along the epipolar line is taken from a lower correlation score; a clean frame is matched as before."""
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.stereo import StereoConfig, StereoMatcher, frame_noise


@pytest.fixture(scope="module")
def narrow(pair_renderer):
    # a 50 mm baseline at 640 mm: one pixel of disparity is ~15 mm of depth (refine_mm_per_px acts)
    return pair_renderer(50.0, {"ring_mcp_aa": -6.0}, 640.0, (20.0, 60.0))


def _result(points, radius):
    win = {n: (int(p[0]) - 30, int(p[1]) - 30, int(p[0]) + 30, int(p[1]) + 30) for n, p in points.items()
           if n != "wrist"}
    return SimpleNamespace(state="tracking", points={n: tuple(p) for n, p in points.items()}, windows=win,
                           radius=radius)


def _noisy(img, sigma, seed):
    rng = np.random.default_rng(seed)
    return np.clip(np.asarray(img, np.float32) + rng.normal(0, sigma, np.shape(img)), 0, 255).astype(np.uint8)


def _index(rig, left, right, ul, rr, cfg):
    m = StereoMatcher(rig, cfg)
    m.match(left, right, ul, rr)  # the first frame gives the hand's depth
    return m.match(left, right, ul, rr)["index"]


def test_frame_noise_reads_the_pixel_noise_not_the_edges(narrow):
    rig, left, right, pts, ul, ur = narrow
    assert frame_noise(left) < 1.0  # the clean render: the hand's smooth shading (a dark panel does not count)
    grey = np.clip(np.asarray(left, np.float32) * 0.5 + 100.0, 0, 255).astype(np.uint8)  # no clipping below
    assert frame_noise(grey) < 0.5
    for sigma in (4.0, 8.0):
        assert frame_noise(_noisy(grey, sigma, 1)) == pytest.approx(sigma, rel=0.2)
    bars = np.full((120, 160), 60, np.uint8)
    bars[:, 40:80] = 200  # strong edges only
    assert frame_noise(bars) == 0.0
    assert frame_noise(np.dstack([bars] * 3)) == 0.0  # BGR
    # the grey wall's flattened frame: the wall at 0, the hand's pixels keep their noise
    flat = _noisy(grey, 8.0, 4)
    flat[np.asarray(left) == 0] = 0
    assert frame_noise(flat) == pytest.approx(8.0, rel=0.2)
    assert frame_noise(np.zeros((120, 160), np.uint8)) == 0.0


def test_a_noisy_frame_takes_the_lower_scoring_refinement(narrow):
    rig, left, right, pts, ul, ur = narrow
    # a low-contrast hand (the grey wall's: ~25 levels above the background) under noise 8: the correct
    # match scores ~0.7, below refine_score
    lo = [(np.asarray(v, np.float32) * 0.1 + 110.0).astype(np.uint8) for v in (left, right)]
    nl, nr = _noisy(lo[0], 8.0, 2), _noisy(lo[1], 8.0, 3)
    assert frame_noise(nl) > 6.0
    off = dict(ur, index=(ur["index"][0] + 2.5, ur["index"][1]))  # 2.5 px of disparity: ~37 mm of depth
    rr = _result(off, 7.0)
    plain = _index(rig, nl, nr, ul, rr, StereoConfig())
    assert plain.reliable and plain.right == pytest.approx(off["index"], abs=0.3)  # below refine_score: kept
    assert plain.score < 0.85
    low = _index(rig, nl, nr, ul, rr, StereoConfig(refine_noisy_score=0.3))
    assert low.reliable and low.score == pytest.approx(plain.score, abs=1e-6)
    assert np.linalg.norm(np.subtract(low.right, ur["index"])) < 1.5
    assert np.linalg.norm(plain.xyz - pts["index"]) > 30.0
    assert np.linalg.norm(low.xyz - pts["index"]) < 0.4 * np.linalg.norm(plain.xyz - pts["index"])
    # above refine_noisy_sigma only
    quiet = _index(rig, nl, nr, ul, rr, StereoConfig(refine_noisy_score=0.3, refine_noisy_sigma=40.0))
    assert quiet.right == pytest.approx(plain.right, abs=1e-9)


def test_a_clean_frame_is_matched_as_without_the_setting(narrow):
    rig, left, right, pts, ul, ur = narrow
    for dx in (0.0, 2.5, 5.0):
        rr = _result(dict(ur, index=(ur["index"][0] + dx, ur["index"][1])), 7.0)
        a = StereoMatcher(rig).match(left, right, ul, rr)
        m = StereoMatcher(rig, StereoConfig(refine_noisy_score=-1.0))
        b = m.match(left, right, ul, rr)
        for n in a:
            assert a[n].reliable == b[n].reliable and a[n].right == b[n].right
        assert m._noise_sd in (None, 0.0)


def test_refine_noisy_settings_are_checked():
    assert StereoConfig().refine_noisy_score is None
    with pytest.raises(HandmimicError, match="refine_noisy_score"):
        StereoConfig(refine_noisy_score=1.5)
    with pytest.raises(HandmimicError, match="refine_noisy_sigma"):
        StereoConfig(refine_noisy_sigma=-1.0)
