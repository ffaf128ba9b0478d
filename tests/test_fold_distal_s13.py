"""Session 13 (fist helper): fold_distal's guards and its IK consumer.

``TrackerConfig.fold_distal_clear_r``: no move onto a spot another tip of the view holds (CH s6: the
moved ring merged with the middle's filter sitting there, and the merge later dropped the ring).
``TrackerConfig.fold_distal_end_dip``: the end line's own depth below the distal segment.
:func:`fold_distal.keep_moved` and ``IKConfig.fold_tip_inset_distal``: the fingers whose tip was moved
onto the distal phalanx, while they stay folded, are solved with this inset instead of the fist's."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import zero_joints
from handmimic.vision import fold_distal
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import ViewResult
from test_ik_fold_inset_fist import _scene
from test_track_fold_distal import R, _finger, _Tr

PTS = {"index": (40.0, 60.0), "middle": (100.0, 112.0), "ring": (160.0, 60.0)}
FIST = {"index": True, "middle": True, "ring": True}


def test_no_move_onto_another_tips_point():
    img = _finger()
    # the ring's reported point sits where the middle would move to (y ~134.5): no move
    pts = dict(PTS, ring=(101.0, 134.0))
    lt = _Tr(FIST)
    lr = ViewResult(0, "tracking", dict(pts))
    assert fold_distal.apply(lt, None, lr, None, (img, None)) == []
    assert lr.points["middle"] == (100.0, 112.0)
    # the same with the check off (0): the move happens
    lt.cfg = TrackerConfig(fold_distal_r=3.0, fold_distal_clear_r=0.0)
    assert fold_distal.apply(lt, None, lr, None, (img, None)) == ["left:middle"]
    # a tip farther than clear_r radii (0.6 * 10 px) does not block it
    lt2 = _Tr(FIST)
    lr2 = ViewResult(0, "tracking", dict(PTS, ring=(100.0, 145.0)))
    assert fold_distal.apply(lt2, None, lr2, None, (img, None)) == ["left:middle"]


def test_end_dip():
    # an end line 20 grey levels below the segment: refused at fold_distal_dip 25, found at end_dip 18
    g = _finger(seg=150)
    g[142:145, 90:111] = 130
    ts, v = fold_distal.profile(g.astype(np.float32), (100.0, 112.0), np.array([0.0, 1.0]), R, 6 * R)
    assert fold_distal.find(ts, v, R, 25.0, 3.0, 0.85) is None
    t = fold_distal.find(ts, v, R, 25.0, 3.0, 0.85, end_dip=18.0)
    assert t is not None and abs((112.0 + t) - (143.0 - 8.5)) < 2.0, t


def test_keep_moved():
    lt, rt = _Tr(FIST), _Tr(FIST)
    m = fold_distal.keep_moved({}, ["left:middle", "right:middle", "left:ring"], lt, rt)
    assert m == {"middle": {"left", "right"}, "ring": {"left"}}
    rt.folded["middle"] = False  # unfolded in the right view: the left one stays
    lt.finger_lost["ring"] = True  # lost in its only view: gone
    m = fold_distal.keep_moved(m, [], lt, rt)
    assert m == {"middle": {"left"}}
    lt.folded["middle"] = False
    assert fold_distal.keep_moved(m, [], lt, None) == {}


def test_keys():
    assert TrackerConfig().fold_distal_clear_r == 0.6 and TrackerConfig().fold_distal_end_dip == 0.0
    for kw in ({"fold_distal_clear_r": -1.0}, {"fold_distal_end_dip": -1.0}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**kw)
    assert IKConfig().fold_tip_inset_distal is None
    for bad in (-0.1, 1.0):
        with pytest.raises(HandmimicError, match="fold_tip_inset_distal"):
            IKConfig(fold_tip_inset_distal=bad)


def _solve(cal, model, pose, xyz, rays, distal, **kw):
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, fold_prior_pip_gain=1.0, fold_prior_index_pip_gain=None,
                                 fold_prior_index_mcp_gain=1.0, **kw))
    s.solve(model.points(zero_joints(), pose))
    s.distal_tips = frozenset(distal)
    return s.solve(xyz, rays=rays, depth_doubt={"index"})


def test_inset_distal_replaces_the_inset_for_moved_fingers_only():
    # both views see the true tip (the point a move onto the distal phalanx gives): with the tip marked
    # moved and fold_tip_inset_distal 0 the solve is the plain one; unmarked it keeps the inset
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, 0.0)
    plain = _solve(cal, model, pose, xyz, rays, (), fold_tip_inset=None)
    inset = _solve(cal, model, pose, xyz, rays, (), fold_tip_inset=0.3)
    moved = _solve(cal, model, pose, xyz, rays, ("index",), fold_tip_inset=0.3, fold_tip_inset_distal=0.0)
    other = _solve(cal, model, pose, xyz, rays, ("middle",), fold_tip_inset=0.3, fold_tip_inset_distal=0.0)
    e = {k: float(np.linalg.norm(r.ray_tips["index"][1] - tip)) for k, r in
         (("plain", plain), ("inset", inset), ("moved", moved), ("other", other))}
    assert e["moved"] == pytest.approx(e["plain"], abs=1e-9) and e["other"] == pytest.approx(e["inset"], abs=1e-9)
    assert e["plain"] < e["inset"], e
