"""IKConfig.fold_single_back_mm: a one-view fold's stereo point (a correlation of the folded cap's
surface) moved back along the left camera's ray before the IK fits it."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from test_ik_unreachable import _setup  # the same hand, pose and calibration


def _folded(model, pose, front_mm):
    """The model's points with the index folded (MCP 70, PIP 85 deg) and its tip ``front_mm`` nearer the
    left camera along its ray (the surface a correlation matches), and the true tip."""
    j = constrain({**zero_joints(), "index_mcp_fe": 70.0, "index_pip_fe": 85.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    return dict(pts, index=tip - front_mm * tip / np.linalg.norm(tip)), tip


def _run(cal, model, pose, pts, back, doubt=("index",), rays=None, one_view=frozenset()):
    s = HandSolver(cal, IKConfig(fold_single_back_mm=back))
    s.solve(model.points(zero_joints(), pose))
    j = constrain({**zero_joints(), "index_mcp_fe": 60.0, "index_pip_fe": 70.0})
    s.solve(model.points(j, pose), depth_doubt=set(doubt))  # curling
    s.fold_one_view_rays = one_view
    return s.solve(pts, rays=rays, depth_doubt=set(doubt))


def test_the_key_is_checked():
    assert IKConfig().fold_single_back_mm is None  # off by default
    assert IKConfig.from_dict({"fold_single_back_mm": 6.0}).fold_single_back_mm == 6.0
    for bad in (-1.0, 60.0):
        with pytest.raises(HandmimicError, match="fold_single_back_mm"):
            IKConfig(fold_single_back_mm=bad)


def test_a_one_view_fold_point_in_front_of_its_tip_is_fitted_behind_it():
    model, pose, cal = _setup()
    pts, tip = _folded(model, pose, 8.0)
    off = _run(cal, model, pose, pts, None)
    on = _run(cal, model, pose, pts, 8.0)
    e_off = np.linalg.norm(model.points(off.joints, pose)["index"] - tip)
    e_on = np.linalg.norm(model.points(on.joints, pose)["index"] - tip)
    assert e_off > 5.0  # eq. 7 follows the surface point
    assert e_on < 1.5
    assert abs(on.joints["index_mcp_fe"] - 70.0) < 3.0 and abs(on.joints["index_pip_fe"] - 85.0) < 3.0
    view, solved = on.ray_tips["index"]  # the fitted tip is the finger's reported 3-D tip
    assert view == "left" and np.linalg.norm(solved - tip) < 1.5
    assert "index" not in off.ray_tips
    # the other fingers are solved as before
    for n in ("middle_mcp_fe", "ring_pip_fe", "thumb_mcp_fe"):
        assert on.joints[n] == pytest.approx(off.joints[n], abs=1e-9)


def test_a_finger_not_in_doubt_or_folded_in_both_views_is_left_alone():
    model, pose, cal = _setup()
    pts, tip = _folded(model, pose, 8.0)
    # not in depth doubt: eq. 7 on the point as before
    a = _run(cal, model, pose, pts, None, doubt=())
    b = _run(cal, model, pose, pts, 8.0, doubt=())
    assert b.joints == pytest.approx(a.joints, abs=1e-9)
    # folded in both views (two trackers' rays, not a one-view fold): the two-ray fold solve as before
    p = np.asarray(pts["index"], float)
    C = np.array([50.0, 0.0, 0.0])
    d = (p - C) / np.linalg.norm(p - C)
    rays = {"index": {"left": ((0.0, 0.0, 0.0), tuple(p / np.linalg.norm(p))), "right": (tuple(C), tuple(d))}}
    a = _run(cal, model, pose, pts, None, rays=rays)
    b = _run(cal, model, pose, pts, 8.0, rays=rays)
    assert b.joints == pytest.approx(a.joints, abs=1e-9)
    # the same rays named a one-view fold's (fold_one_view_rays): the moved point's rays, a different solve
    c = _run(cal, model, pose, pts, 8.0, rays=rays, one_view=frozenset({"index"}))
    d0 = _run(cal, model, pose, pts, None, rays=rays, one_view=frozenset({"index"}))
    tc = np.linalg.norm(model.points(c.joints, pose)["index"] - tip)
    td = np.linalg.norm(model.points(d0.joints, pose)["index"] - tip)
    assert tc < td
