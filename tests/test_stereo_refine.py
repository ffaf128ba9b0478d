"""Stereo matching beyond the tracker-judged match (§3.3): the wrist's correlation fallback, the
refinement of a tip's right tracker point along the epipolar line, and the reasons of unreliable points."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.hand.model import HandModel, HandPose, constrain, zero_joints
from handmimic.vision.stereo import StereoConfig, StereoMatcher

NAMES = ("thumb", "index", "middle", "ring", "wrist")


def _render(rig, joints, pose):
    from handmimic.synth.render import StereoRenderer

    with StereoRenderer(rig) as r:
        left, right = r.render(joints, pose)
    pts = HandModel().points(joints, pose)
    ul = {n: rig.project(pts[n][None], "left")[0] for n in NAMES}
    ur = {n: rig.project(pts[n][None], "right")[0] for n in NAMES}
    return left, right, pts, ul, ur


def _result(points, radius):
    win = {n: (int(p[0]) - 30, int(p[1]) - 30, int(p[0]) + 30, int(p[1]) + 30) for n, p in points.items()
           if n != "wrist"}  # (the tracker gives the wrist no window)
    return SimpleNamespace(state="tracking", points={n: tuple(p) for n, p in points.items()}, windows=win,
                           radius=radius)


@pytest.fixture(scope="module")
def wide():
    rig = Rig.ideal(640, 480, baseline_mm=100.0)
    j = constrain({**zero_joints(), "index_mcp_fe": 30.0, "index_pip_fe": 35.0})
    return (rig,) + _render(rig, j, HandPose.facing_camera(450.0, offset=(40.0, 80.0)))


@pytest.fixture(scope="module")
def narrow():
    # a 50 mm baseline at 640 mm: one pixel of disparity is ~15 mm of depth
    rig = Rig.ideal(640, 480, baseline_mm=50.0)
    j = constrain({**zero_joints(), "ring_mcp_aa": -6.0})
    return (rig,) + _render(rig, j, HandPose.facing_camera(640.0, offset=(20.0, 60.0)))


def test_a_wrist_off_the_epipolar_line_is_matched_by_correlation(wide):
    rig, left, right, pts, ul, ur = wide
    # the right tracker put the wrist 12 px lower on the forearm: off the line
    rr = _result(dict(ur, wrist=(ur["wrist"][0] + 1.0, ur["wrist"][1] + 12.0)), 9.0)
    plain = StereoMatcher(rig, StereoConfig(fallback="none")).match(left, right, ul, rr)["wrist"]
    assert not plain.reliable and plain.reason == "epipolar"
    sp = StereoMatcher(rig).match(left, right, ul, rr)["wrist"]
    assert sp.reliable and sp.reason == ""
    assert abs(sp.right[1] - ur["wrist"][1]) < 2.0 and abs(sp.right[0] - ur["wrist"][0]) < 3.0
    assert np.linalg.norm(sp.xyz - pts["wrist"]) < 8.0
    # a fingertip off the line is not rescued that way: both trackers are usually off the tip then
    rr2 = _result(dict(ur, index=(ur["index"][0], ur["index"][1] + 12.0)), 9.0)
    res = StereoMatcher(rig).match(left, right, ul, rr2)
    assert not res["index"].reliable and res["index"].reason == "epipolar"
    assert res["middle"].reliable


def test_a_tracker_point_off_along_the_line_is_refined_at_a_narrow_baseline(narrow):
    rig, left, right, pts, ul, ur = narrow
    off = dict(ur, index=(ur["index"][0] + 2.5, ur["index"][1]))  # 2.5 px of disparity: ~37 mm of depth
    rr = _result(off, 7.0)
    errs = {}
    for refine in (False, True):
        m = StereoMatcher(rig, StereoConfig(refine=refine))
        m.match(left, right, ul, rr)  # the first frame gives the hand's depth
        sp = m.match(left, right, ul, rr)["index"]
        assert sp.reliable
        errs[refine] = float(np.linalg.norm(sp.xyz - pts["index"]))
        if refine:
            assert np.linalg.norm(np.subtract(sp.right, ur["index"])) < 1.0
            assert sp.score >= 0.85
    assert errs[False] > 25.0 and errs[True] < 8.0, errs


def test_no_refinement_at_a_wide_baseline(wide):
    rig, left, right, pts, ul, ur = wide
    rr = _result(dict(ur, index=(ur["index"][0] + 1.5, ur["index"][1])), 9.0)
    m = StereoMatcher(rig)
    m.match(left, right, ul, rr)
    sp = m.match(left, right, ul, rr)["index"]  # 450 mm, 100 mm: 3.6 mm per pixel, below refine_mm_per_px
    assert sp.reliable and sp.right == pytest.approx((ur["index"][0] + 1.5, ur["index"][1]))


def test_reasons_of_unreliable_points(wide):
    rig, left, right, pts, ul, ur = wide
    rr = _result(dict(ur, ring=(ur["ring"][0], ur["ring"][1] + 15.0)), 9.0)
    res = StereoMatcher(rig).match(left, right, dict(ul, thumb=None), rr)
    assert res["thumb"].reason == "no_left" and res["ring"].reason == "epipolar"
    assert all(res[n].reliable and res[n].reason == "" for n in ("index", "middle", "wrist"))
    blank = np.zeros_like(right)
    res = StereoMatcher(rig, StereoConfig(correlate="always")).match(left, blank, ul, radius_px=9.0)
    assert all(not sp.reliable and sp.reason for sp in res.values())


def test_refine_settings_are_checked():
    from handmimic.errors import HandmimicError

    with pytest.raises(HandmimicError, match="fallback"):
        StereoConfig(fallback="some")
    with pytest.raises(HandmimicError, match="refine_px"):
        StereoConfig(refine_px=0)


def test_a_one_view_fold_far_from_the_other_views_knuckle_is_not_made_reliable(wide):
    rig, left, right, pts, ul, ur = wide
    # the right view folded its index tip (matched from the right view); the left tracker's point is
    # on the knuckle, ~4.5 radii above the tip: consistent. The same left point 200 px away is not.
    knuckle = dict(ul, index=(ul["index"][0], ul["index"][1] - 40.0))
    far = dict(ul, index=(ul["index"][0] - 200.0, ul["index"][1] - 100.0))
    rr = _result(ur, 9.0)
    fold = {"left": {}, "right": {"index": True}}
    assert StereoMatcher(rig).match(left, right, knuckle, rr, folded=fold)["index"].reliable
    sp = StereoMatcher(rig).match(left, right, far, rr, folded=fold)["index"]
    assert not sp.reliable and sp.reason == "reach"
    assert StereoMatcher(rig, StereoConfig(fold_reach_r=0)).match(left, right, far, rr, folded=fold)["index"].reliable


@pytest.mark.parametrize("rig_name", ["wide", "narrow"])
def test_the_wrist_fallback_on_later_frames(rig_name, request):
    # later frames know the hand's depth: a wide baseline moves the tracker's wrist onto the line (a
    # pixel is worth little depth there), a narrow one correlates
    rig, left, right, pts, ul, ur = request.getfixturevalue(rig_name)
    rr = _result(dict(ur, wrist=(ur["wrist"][0] + 0.5, ur["wrist"][1] + 12.0)), 9.0)
    m = StereoMatcher(rig)
    for _ in range(3):
        sp = m.match(left, right, ul, rr)["wrist"]
        assert sp.reliable, sp.reason
        assert abs(sp.right[0] - ur["wrist"][0]) < 1.5
    assert np.linalg.norm(sp.xyz - pts["wrist"]) < 10.0
    assert m._refine_now == (rig_name == "narrow")
