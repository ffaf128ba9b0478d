"""IKConfig.thumb_max_residual_mm: a thumb's stereo tip that no thumb posture reaches is solved on its
camera rays (TM seed 10: the right tracker's thumb slid 5-18 px along the epipolar line over the palm,
the stereo tip 83-370 mm too deep, the thumb chain 67-350 mm from it)."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints

THUMB = {"thumb_tm_fe": 50.0, "thumb_mcp_aa": 5.0, "thumb_mcp_fe": 42.0, "thumb_ip_fe": 44.0}
RIGHT = np.array([56.0, 0.0, 0.0])  # the right camera's centre in the left camera frame, mm


def _setup():
    params = HandParams(side="right")
    pose = HandPose.facing_camera(620.0, offset=(20.0, 60.0))
    return HandModel(params), pose, HandCalibration(params, pose.R, pose.t)


def _ray(o, p):
    d = np.asarray(p, float) - o
    return o, d / np.linalg.norm(d)


def _solve(lim, depth_mm):
    model, pose, cal = _setup()
    pts = model.points(constrain({**zero_joints(), **THUMB}), pose)
    tip = np.asarray(pts["thumb"], float)
    bad = dict(pts)
    bad["thumb"] = tip + depth_mm * tip / np.linalg.norm(tip)  # on the left ray, too deep
    rays = {"thumb": {"left": _ray(np.zeros(3), tip), "right": _ray(RIGHT, bad["thumb"])}}
    s = HandSolver(cal, IKConfig(thumb_max_residual_mm=lim))
    for _ in range(3):
        s.solve(pts)  # tracked right so far: the prediction is the true posture
    return model, pose, tip, s.solve(bad, rays=rays)


def test_the_key_is_checked():
    with pytest.raises(HandmimicError, match="thumb_max_residual_mm"):
        IKConfig(thumb_max_residual_mm=0.0)
    assert IKConfig.from_dict({"thumb_max_residual_mm": None}).thumb_max_residual_mm is None


def test_an_unreachable_thumb_tip_goes_on_its_rays():
    model, pose, tip, exact = _solve(None, 90.0)
    _, _, _, gated = _solve(20.0, 90.0)
    assert exact.residual_mm["thumb"] > 20.0 and not exact.ray_tips
    assert np.linalg.norm(model.points(exact.joints, pose)["thumb"] - tip) > 15.0  # a failed tip
    view, solved = gated.ray_tips["thumb"]
    # the ray solve's own choice of ray (here the right one, whose point slid: the prior toward the last
    # posture puts its tip 8.5 mm from the truth; the exact solve 19 mm)
    assert view in ("left", "right")
    assert np.linalg.norm(solved - tip) < 10.0
    assert np.linalg.norm(model.points(gated.joints, pose)["thumb"] - solved) < 1e-6
    assert not limit_violations(gated.joints)
    for n in ("index_mcp_fe", "index_pip_fe", "middle_mcp_fe", "ring_pip_fe"):
        assert gated.joints[n] == pytest.approx(exact.joints[n], abs=1e-9)


def test_a_reachable_thumb_tip_is_solved_as_before():
    _, _, _, a = _solve(None, 0.0)
    _, _, _, b = _solve(20.0, 0.0)
    assert not b.ray_tips and b.residual_mm["thumb"] < 1.0
    for n, v in a.joints.items():
        assert b.joints[n] == pytest.approx(v, abs=1e-9)
