"""The monocular mode of §5: length ratios against the initial pose, one camera."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.model import HUMAN_JOINTS, HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints
from handmimic.hand.mono import MonoConfig, MonoSolver, calibrate_mono

RIG = Rig.ideal(640, 480, baseline_mm=None)


def _uv(model, joints, pose):
    return {k: RIG.project(v[None], "left")[0] for k, v in model.points(joints, pose).items()}


@pytest.fixture()
def hand():
    params = HandParams().scaled(1.05)
    pose = HandPose.facing_camera(480.0, roll_deg=5.0, offset=(0.0, 70.0))
    return HandModel(params), pose, HandCalibration(params)


def test_pose_from_the_initial_2d_points(hand):
    model, pose, cal0 = hand
    cal = calibrate_mono([_uv(model, zero_joints(), pose)] * 10, RIG, cal0)
    np.testing.assert_allclose(cal.palm_R, pose.R, atol=1e-3)
    np.testing.assert_allclose(cal.wrist, pose.t, atol=0.5)
    # without a hand size: the default hand, side from the thumb
    assert calibrate_mono([_uv(model, zero_joints(), pose)], RIG).side == "right"


def test_flexion_along_the_curl_is_recovered(hand):
    model, pose, cal0 = hand
    frames = [_uv(model, zero_joints(), pose)] * 10
    solver = MonoSolver(calibrate_mono(frames, RIG, cal0), RIG)
    for f in frames:
        r = solver.solve(f)
    assert all(abs(v) < 1e-4 for v in r.joints.values())
    for c in np.linspace(0.1, 0.9, 9):
        j = constrain({**zero_joints(), "index_mcp_fe": 75 * c, "index_pip_fe": 100 * c,
                       "ring_mcp_fe": 60 * c, "ring_pip_fe": 80 * c})
        r = solver.solve(_uv(model, j, pose))
    assert r.joints["index_mcp_fe"] == pytest.approx(j["index_mcp_fe"], abs=4.0)
    assert r.joints["index_pip_fe"] == pytest.approx(j["index_pip_fe"], abs=4.0)
    assert r.joints["ring_pip_fe"] == pytest.approx(j["ring_pip_fe"], abs=8.0)  # off the assumed curl
    assert r.joints["middle_mcp_fe"] == pytest.approx(0.0, abs=1.0)
    assert tuple(r.joints) == HUMAN_JOINTS


def test_abduction_reads_from_the_finger_direction(hand):
    model, pose, cal0 = hand
    solver = MonoSolver(calibrate_mono([_uv(model, zero_joints(), pose)], RIG, cal0), RIG)
    r = solver.solve(_uv(model, {**zero_joints(), "index_mcp_aa": 10.0}, pose))
    assert r.joints["index_mcp_aa"] == pytest.approx(10.0, abs=1.5)


def test_garbage_and_missing_points(hand):
    model, pose, cal0 = hand
    solver = MonoSolver(calibrate_mono([_uv(model, zero_joints(), pose)], RIG, cal0), RIG)
    for uv in ({}, {"index": (np.nan, 1.0), "thumb": (1e9, -1e9), "wrist": "x"}, {"middle": (0.0, 0.0)}):
        r = solver.solve(uv)
        assert all(math.isfinite(v) for v in r.joints.values())
        assert not limit_violations(r.joints)
    with pytest.raises(HandmimicError, match="lack the points"):
        calibrate_mono([{"wrist": (1, 2)}], RIG)
    with pytest.raises(HandmimicError, match="unknown key"):
        MonoConfig.from_dict({"curl": 1})
