"""Stereo correspondence and triangulation (§3.3): projected truth, rendered pairs, agreement checks."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.model import HandModel, HandPose, constrain, zero_joints
from handmimic.vision.stereo import StereoConfig, StereoMatcher, triangulate_points

NAMES = ("thumb", "index", "middle", "ring", "wrist")


def test_triangulation_of_projected_truth_with_distortion():
    rig = Rig.ideal(640, 480, baseline_mm=90.0, D1=[-0.25, 0.04, 5e-4, -5e-4, 0], D2=[0.05, -0.02, 0, 1e-4, 0],
                    toe_in_deg=4.0)
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(-120, 120, 50), rng.uniform(-90, 90, 50), rng.uniform(350, 650, 50)])
    left = {i: rig.project(X[i][None], "left")[0] for i in range(50)}
    right = {i: rig.project(X[i][None], "right")[0] for i in range(50)}
    out = triangulate_points(rig, left, right)
    err = np.array([np.linalg.norm(out[i] - X[i]) for i in range(50)])
    assert err.max() < 1e-3


@pytest.fixture(scope="module")
def rendered():
    from handmimic.synth.render import StereoRenderer

    rig = Rig.ideal(640, 480, baseline_mm=100.0)
    model = HandModel()
    j = constrain({**zero_joints(), "index_mcp_fe": 25.0, "index_pip_fe": 30.0, "ring_mcp_aa": -8.0})
    pose = HandPose.facing_camera(480.0, offset=(50.0, 80.0))
    with StereoRenderer(rig) as r:
        left, right = r.render(j, pose)
    pts = model.points(j, pose)
    return rig, left, right, pts


def _uv(rig, pts, view):
    return {n: rig.project(pts[n][None], view)[0] for n in NAMES}


def test_epipolar_match_on_a_rendered_pair(rendered):
    rig, left, right, pts = rendered
    res = StereoMatcher(rig).match(left, right, _uv(rig, pts, "left"), radius_px=9.0)
    truth_r = _uv(rig, pts, "right")
    for n in NAMES:
        sp = res[n]
        assert sp.reliable, n
        assert sp.score > 0.8
        assert np.linalg.norm(np.subtract(sp.right, truth_r[n])) < 3.0, n
        assert np.linalg.norm(sp.xyz - pts[n]) < 8.0, n
        assert sp.epipolar_px < 1.6


def test_search_inside_the_right_window_and_agreement_with_the_right_tracker(rendered):
    rig, left, right, pts = rendered
    ul, ur = _uv(rig, pts, "left"), _uv(rig, pts, "right")
    win = {n: (int(ur[n][0]) - 30, int(ur[n][1]) - 30, int(ur[n][0]) + 30, int(ur[n][1]) + 30) for n in NAMES}
    good = SimpleNamespace(state="tracking", points={n: tuple(ur[n]) for n in NAMES}, windows=win, radius=9.0)
    res = StereoMatcher(rig).match(left, right, ul, good)
    assert all(res[n].reliable for n in NAMES)
    # the right tracker says the index tip is 15 px below the epipolar line: unreliable
    bad_pts = dict(good.points, index=(ur["index"][0], ur["index"][1] + 15.0))
    res = StereoMatcher(rig).match(left, right, ul, SimpleNamespace(**{**vars(good), "points": bad_pts}))
    assert not res["index"].reliable and res["index"].epipolar_px > 10
    assert res["middle"].reliable
    # a window that misses the epipolar line, without a tracker point: no match
    far = dict(win, ring=(0, 0, 40, 40))
    no_ring = {n: p for n, p in good.points.items() if n != "ring"}
    res = StereoMatcher(rig).match(left, right, ul, SimpleNamespace(**{**vars(good), "windows": far,
                                                                     "points": no_ring}))
    assert res["ring"].right is None and not res["ring"].reliable
    # the tracker's point outside its own (prediction) window, as for a tip found folded below its
    # knuckle: it is still checked on the epipolar line, and triangulated
    res = StereoMatcher(rig).match(left, right, ul, SimpleNamespace(**{**vars(good), "windows": far}))
    assert res["ring"].reliable and np.linalg.norm(res["ring"].xyz - pts["ring"]) < 3.0


def test_disparity_jump_is_unreliable(rendered):
    rig, left, right, pts = rendered
    ul = _uv(rig, pts, "left")
    m = StereoMatcher(rig)
    assert m.match(left, right, ul, radius_px=9.0)["middle"].reliable
    m._disp["middle"] += 40.0  # as if the previous frame had been 40 px off
    assert not m.match(left, right, ul, radius_px=9.0)["middle"].reliable


def test_missing_and_nonfinite_left_points(rendered):
    rig, left, right, _ = rendered
    res = StereoMatcher(rig).match(left, right, {"index": None, "thumb": (np.nan, 3.0), "ring": (-500.0, 9e9)})
    assert all(res[n].xyz is None and not res[n].reliable for n in res)


def test_config_and_monocular_rig_errors():
    with pytest.raises(HandmimicError, match="band_px"):
        StereoConfig(band_px=0)
    with pytest.raises(HandmimicError, match="unknown key"):
        StereoConfig.from_dict({"band": 1})
    with pytest.raises(HandmimicError, match="stereo rig"):
        StereoMatcher(Rig.ideal(640, 480, baseline_mm=None))


@pytest.fixture(scope="module")
def distorted():
    """The open hand 520 mm away, rendered through an 80 mm rig with lens distortion in both views:
    (rig, left, right, 3-D points)."""
    from handmimic.synth.render import StereoRenderer

    rig = Rig.ideal(640, 480, baseline_mm=80.0, D1=[-0.22, 0.04, 5e-4, 0, 0], D2=[-0.18, 0.02, 0, -5e-4, 0])
    pose = HandPose.facing_camera(520.0, offset=(40.0, 85.0))
    with StereoRenderer(rig) as r:
        left, right = r.render(zero_joints(), pose)
    return rig, left, right, HandModel().points(zero_joints(), pose)


def test_epipolar_match_through_lens_distortion(distorted):
    rig, left, right, pts = distorted
    res = StereoMatcher(rig).match(left, right, _uv(rig, pts, "left"), radius_px=8.0)
    for n in NAMES:
        assert res[n].reliable, n
        assert np.linalg.norm(res[n].xyz - pts[n]) < 8.0, n


def test_the_correlate_modes_give_the_same_reliable_points(rendered):
    rig, left, right, pts = rendered
    ul, ur = _uv(rig, pts, "left"), _uv(rig, pts, "right")
    win = {n: (int(ur[n][0]) - 30, int(ur[n][1]) - 30, int(ur[n][0]) + 30, int(ur[n][1]) + 30) for n in NAMES}
    off = {n: tuple(ur[n]) for n in NAMES}
    off["index"] = (ur["index"][0], ur["index"][1] + 15.0)  # off the epipolar line: fails the checks
    rr = SimpleNamespace(state="tracking", points=off, windows=win, radius=9.0)
    # (the modes of the tracker-judged match: without the refinement near the tracker's point)
    res = {c: StereoMatcher(rig, StereoConfig(correlate=c, refine=False)).match(left, right, ul, rr)
           for c in ("always", "failed", "missing")}
    for n in NAMES:
        flags = {c: res[c][n].reliable for c in res}
        assert len(set(flags.values())) == 1, (n, flags)
        if res["always"][n].reliable:
            for c in ("failed", "missing"):
                assert np.allclose(res[c][n].xyz, res["always"][n].xyz, atol=1e-6), (n, c)
    assert not res["always"]["index"].reliable
    # "always" and "failed" search the index tip by correlation and find it on the line; "missing" reports
    # the tracker's point as it is, unsearched
    for c in ("always", "failed"):
        assert np.linalg.norm(np.subtract(res[c]["index"].right, ur["index"])) < 3.0
        assert res[c]["index"].score > 0.8
    assert res["missing"]["index"].right == pytest.approx(off["index"])
    assert res["missing"]["index"].score == 0.0 and res["always"]["middle"].score > 0.8
    with pytest.raises(HandmimicError, match="correlate"):
        StereoConfig(correlate="sometimes")


@pytest.mark.parametrize("kind", ["gradient", "grey"])
def test_features_of_a_region_equal_those_of_the_whole_image(kind):
    from handmimic.vision import stereo as st

    rng = np.random.default_rng(3)
    img = cv2_blur(rng.integers(0, 256, (60, 80)).astype(np.uint8))
    full = st._features(img, kind)
    pad = np.pad(full, 40, mode="edge")  # the border rule of the search regions: replicate
    for xa, ya, xb, yb in [(10, 12, 40, 30), (-7, -5, 20, 16), (55, 40, 95, 70), (-30, 20, 110, 25)]:
        got = st._region(img, xa, ya, xb, yb, kind)
        np.testing.assert_allclose(got, pad[ya + 40:yb + 40, xa + 40:xb + 40], rtol=1e-5, atol=1e-4)
    import cv2

    for uv in [(30.3, 20.7), (1.2, 58.6), (79.5, 0.4)]:
        np.testing.assert_allclose(st._template(img, uv, 6, kind), cv2.getRectSubPix(full, (13, 13), uv),
                                   rtol=1e-5, atol=1e-4)


def cv2_blur(img):
    import cv2

    return cv2.GaussianBlur(img, (0, 0), 2.0)


def test_a_flat_right_view_gives_no_reliable_match(rendered):
    """Correlation against a textureless region is rounding noise (it can reach 1): it scores -1."""
    rig, left, _, pts = rendered
    blank = np.zeros_like(left)
    res = StereoMatcher(rig, StereoConfig(correlate="always")).match(left, blank, _uv(rig, pts, "left"), radius_px=9.0)
    assert all(not res[n].reliable and res[n].score <= -1.0 for n in NAMES)


def test_undistort_normalized_equals_the_two_rig_methods_bit_for_bit():
    rig = Rig.ideal(640, 480, baseline_mm=90.0, D1=[-0.25, 0.04, 5e-4, -5e-4, 0], D2=[0.05, -0.02, 0, 1e-4, 0])
    rng = np.random.default_rng(1)
    uv = rng.uniform([-20, -20], [660, 500], (400, 2))
    for view in ("left", "right"):
        n, q = rig.undistort_normalized(uv, view)
        assert np.array_equal(n, rig.normalized_points(uv, view)) and np.array_equal(q, rig.undistort_points(uv, view))
        n1, q1 = rig.undistort_normalized(uv[:1], view)  # one point alone: the same values (to SIMD rounding)
        assert np.allclose(n1, n[:1], rtol=0, atol=1e-12) and np.allclose(q1, q[:1], rtol=0, atol=1e-9)
    plain = Rig.ideal(640, 480, baseline_mm=90.0)
    n, q = plain.undistort_normalized(uv, "left")
    assert np.array_equal(q, uv) and np.allclose(n, plain.normalized_points(uv, "left"), atol=1e-15)
    assert rig.undistort_normalized(np.zeros((0, 2)), "left")[0].shape == (0, 2)


def test_the_frame_cache_of_undistorted_points_changes_no_match(distorted):
    """With lens distortion the matcher undistorts each pixel once per frame (StereoMatcher._undist):
    the same StereoPoints as undistorting every time (the cache emptied on each use). Not bit for bit:
    cv2.undistortPoints on a batch may take another SIMD path than on one point (a CI machine gave
    3e-8 px), so positions agree to 1e-6 px / 1e-6 mm."""
    rig, left, right, pts = distorted
    ul, ur = _uv(rig, pts, "left"), _uv(rig, pts, "right")
    win = {n: (int(ur[n][0]) - 30, int(ur[n][1]) - 30, int(ur[n][0]) + 30, int(ur[n][1]) + 30) for n in NAMES}
    rr = SimpleNamespace(state="tracking", points={n: tuple(ur[n] + 0.3) for n in NAMES}, windows=win, radius=8.0)

    class Uncached(StereoMatcher):
        def _undist(self, view, pts_):
            self._nc[view].clear()
            return super()._undist(view, pts_)

    for right_result in (None, rr):
        for cfg in (StereoConfig(), StereoConfig(correlate="always", refine=False)):
            a = StereoMatcher(rig, cfg).match(left, right, ul, right_result, radius_px=8.0)
            b = Uncached(rig, cfg).match(left, right, ul, right_result, radius_px=8.0)
            for n in NAMES:
                assert a[n].reliable == b[n].reliable, n
                if a[n].right is None or b[n].right is None:
                    assert a[n].right is None and b[n].right is None, n
                    continue
                assert np.allclose(a[n].right, b[n].right, rtol=0, atol=1e-6), n
                assert np.allclose(a[n].xyz, b[n].xyz, rtol=0, atol=1e-6), n
                assert abs(a[n].disparity_px - b[n].disparity_px) < 1e-6, n
            assert sum(a[n].reliable for n in NAMES) >= 4
