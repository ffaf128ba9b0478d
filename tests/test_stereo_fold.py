"""Stereo matching of folded fingertips (§3.3 with the trackers' fold flags): one view folded only,
a fold that jumps the disparity, and a wrong point that must stay unreliable."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.vision.stereo import StereoMatcher

NAMES = ("thumb", "index", "middle", "ring", "wrist")


def _result(points, ur):
    win = {n: (int(p[0]) - 30, int(p[1]) - 30, int(p[0]) + 30, int(p[1]) + 30) for n, p in points.items()}
    return SimpleNamespace(state="tracking", points=dict(points), windows=win, radius=9.0)


def test_right_view_folded_only_is_matched_from_the_right(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    knuckle = dict(ul, index=(ul["index"][0], ul["index"][1] - 50.0))  # the left tracker stayed on the knuckle
    rr = _result({n: tuple(p) for n, p in ur.items()}, ur)
    m = StereoMatcher(rig)
    plain = m.match(left, right, knuckle, rr)
    assert not plain["index"].reliable  # the two trackers disagree: no 3-D point
    res = StereoMatcher(rig).match(left, right, knuckle, rr, folded={"left": {}, "right": {"index": True}})
    sp = res["index"]
    assert sp.reliable and np.linalg.norm(sp.xyz - pts["index"]) < 5.0
    assert sp.right == pytest.approx(tuple(ur["index"]))
    assert all(res[n].reliable for n in NAMES)


def test_left_view_folded_only_ignores_the_right_trackers_knuckle(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    pr = {n: tuple(p) for n, p in ur.items()}
    pr["index"] = (ur["index"][0], ur["index"][1] - 50.0)  # the right tracker stayed on the knuckle
    rr = _result(pr, ur)
    assert not StereoMatcher(rig).match(left, right, ul, rr)["index"].reliable
    m = StereoMatcher(rig)
    for _ in range(3):  # a new match needs a high score, or a steady disparity over 3 frames (a folded tip rests)
        sp = m.match(left, right, ul, rr, folded={"left": {"index": True}})["index"]
    assert sp.reliable and np.linalg.norm(sp.xyz - pts["index"]) < 5.0
    assert np.linalg.norm(np.subtract(sp.right, ur["index"])) < 3.0


def test_a_fold_resets_the_disparity_gate(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    rr = _result({n: tuple(p) for n, p in ur.items()}, ur)
    m = StereoMatcher(rig)
    assert m.match(left, right, ul, rr)["index"].reliable
    m._disp["index"] += 40.0  # the open tip's disparity: the folded tip is 20-40 mm nearer
    assert not m.match(left, right, ul, rr)["index"].reliable
    both = {"left": {"index": True}, "right": {"index": True}}
    assert m.match(left, right, ul, rr, folded=both)["index"].reliable
    assert m.match(left, right, ul, rr, folded=both)["index"].reliable  # and stays so


def test_a_folded_point_off_the_hand_is_not_made_reliable(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    rr = _result({n: tuple(p) for n, p in ur.items()}, ur)
    off = dict(ul, index=(15.0, 15.0))  # the dark background, no hand there
    m = StereoMatcher(rig)
    for _ in range(4):
        assert not m.match(left, right, off, rr, folded={"left": {"index": True}})["index"].reliable
    rr2 = _result(dict(rr.points, index=(620.0, 20.0)), ur)
    res = StereoMatcher(rig).match(left, right, ul, rr2, folded={"right": {"index": True}})
    assert not res["index"].reliable


def test_a_fold_found_on_another_fingers_tip_is_not_made_reliable(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    pr = {n: tuple(p) for n, p in ur.items()}
    pr["ring"] = (ur["ring"][0], ur["ring"][1] - 50.0)
    rr = _result(pr, ur)
    dup = dict(ul, ring=tuple(ul["middle"]))  # the left "fold" of the ring is the middle tip
    m = StereoMatcher(rig)
    for _ in range(4):
        res = m.match(left, right, dup, rr, folded={"left": {"ring": True}})
        assert res["middle"].reliable and not res["ring"].reliable


def test_a_single_view_fold_needs_the_wrist_in_the_frame(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    pr = {n: tuple(p) for n, p in ur.items()}
    pr["index"] = (ur["index"][0], ur["index"][1] - 50.0)
    rr = _result(pr, ur)
    no_wrist = {n: p for n, p in ul.items() if n != "wrist"}
    m = StereoMatcher(rig)
    for _ in range(4):  # the palm's depth is unknown: a point folded in one view only is not trusted
        assert not m.match(left, right, no_wrist, rr, folded={"left": {"index": True}})["index"].reliable
