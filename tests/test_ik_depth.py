"""IKConfig.depth_weight: a long finger's stereo tip weighed less along the left camera's ray."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints

LONG = ("index", "middle", "ring")


def _setup():
    params = HandParams(side="right")
    pose = HandPose.facing_camera(480.0, roll_deg=12.0, offset=(15.0, -40.0))
    return HandModel(params), pose, HandCalibration(params, pose.R, pose.t)


def test_depth_weight_is_checked():
    with pytest.raises(HandmimicError, match="depth_weight"):
        IKConfig(depth_weight=1.5)
    with pytest.raises(HandmimicError, match="depth_weight"):
        IKConfig(depth_weight=-0.1)
    assert IKConfig.from_dict({"depth_weight": 0.05}).depth_weight == 0.05
    assert IKConfig().depth_weight is None  # off: the paper's exact tip


@pytest.mark.parametrize("dw", [0.02, 0.2, 1.0])  # 0: the depth is free, the start decides it
def test_a_true_tip_held_still_gives_the_true_joints(dw):
    model, pose, cal = _setup()
    solver = HandSolver(cal, IKConfig(depth_weight=dw))
    j = constrain({**zero_joints(), "index_mcp_fe": 30.0, "index_pip_fe": 60.0,
                   "middle_mcp_fe": 10.0, "middle_pip_fe": 90.0, "ring_mcp_fe": 45.0, "ring_pip_fe": 20.0})
    solver.solve(model.points(j, pose))  # the previous frames: the same posture
    solver.solve(model.points(j, pose))
    r = solver.solve(model.points(j, pose))
    for f in LONG:
        assert r.joints[f"{f}_mcp_fe"] == pytest.approx(j[f"{f}_mcp_fe"], abs=0.5)
        assert r.joints[f"{f}_pip_fe"] == pytest.approx(j[f"{f}_pip_fe"], abs=0.5)
        assert r.residual_mm[f] < 0.5
    assert not limit_violations(r.joints)


def test_a_depth_error_moves_the_joints_less_with_no_depth_weight():
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": 40.0, "index_pip_fe": 90.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    bad = dict(pts)
    bad["index"] = tip + 12.0 * tip / np.linalg.norm(tip)  # 12 mm deeper along the left camera's ray
    err = {}
    for dw in (None, 0.0):
        solver = HandSolver(cal, IKConfig(depth_weight=dw))
        solver.solve(pts)
        solver.solve(pts)  # held: the prediction is the true posture
        r = solver.solve(bad)
        err[dw] = max(abs(r.joints["index_mcp_fe"] - 40.0), abs(r.joints["index_pip_fe"] - 90.0))
        # the solved tip stays on the measured tip's ray (its image position)
        p = model.points(r.joints, pose)["index"]
        u = tip / np.linalg.norm(tip)
        assert np.linalg.norm((p - tip) - ((p - tip) @ u) * u) < 1.0
    assert err[None] > 5.0  # the exact solve follows the depth error
    assert err[0.0] < min(2.0, 0.3 * err[None])  # the ray solve keeps (nearly) the held posture
