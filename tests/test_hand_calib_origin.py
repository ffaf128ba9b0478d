"""calibrate_hand(origin="tips"): the scale and the roots' place along the hand from the fingertips, not the wrist point."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import calibrate_hand
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, zero_joints
from handmimic.pipeline import PipelineConfig

FINGERS3 = ("index", "middle", "ring")


def _hand(scale, side="right", jitter=(1.03, 0.97, 1.02)):
    p = HandParams(side=side).scaled(scale)
    for f, k in zip(FINGERS3, jitter):
        p.fingers[f].lengths = tuple(k * v for v in p.fingers[f].lengths)
    return p


def _frames(params, pose, wrist_shift_mm, n=8):
    """Open-hand points with the wrist point moved ``wrist_shift_mm`` along the hand toward the fingers
    (a silhouette landmark rather than the wrist joint)."""
    pts = HandModel(params).points(zero_joints(), pose)
    up = pose.R @ np.array([0.0, 1.0, 0.0])  # the palm frame's y: wrist -> fingers
    pts = dict(pts, wrist=pts["wrist"] + wrist_shift_mm * up)
    return [dict(pts) for _ in range(n)]


def _len_err(cal, params):
    return [sum(cal.params.fingers[f].lengths) / sum(params.fingers[f].lengths) - 1 for f in FINGERS3]


def test_origin_is_checked():
    with pytest.raises(HandmimicError, match="origin"):
        calibrate_hand(_frames(_hand(1.0), HandPose.facing_camera(450.0), 0.0), origin="palm")
    assert PipelineConfig().calib_origin == "tips"  # the pipeline's default
    assert PipelineConfig.from_dict({}).calib_origin == "tips"
    assert PipelineConfig.from_dict({"calib_origin": "wrist"}).calib_origin == "wrist"  # as before
    with pytest.raises(HandmimicError, match="calib_origin"):
        PipelineConfig.from_dict({"calib_origin": "elbow"})


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("scale", [0.87, 1.1])
def test_tips_origin_recovers_the_lengths_with_a_shifted_wrist_point(scale, side):
    params = _hand(scale, side)
    pose = HandPose.facing_camera(450.0, roll_deg=6.0, offset=(20.0, 40.0))
    frames = _frames(params, pose, 5.0)
    old = calibrate_hand(frames, motion=False, side=side)
    new = calibrate_hand(frames, motion=False, side=side, origin="tips")
    assert max(_len_err(old, params)) < -0.02  # every finger > 2 % short from the wrist point
    assert max(abs(e) for e in _len_err(new, params)) < 0.006
    assert new.scale == pytest.approx(scale, rel=0.02)
    # the roots where the true ones are, seen from the (shifted) wrist point
    up = np.array([0.0, 1.0, 0.0])
    for f in FINGERS3:
        true_root = np.asarray(params.fingers[f].root) - 5.0 * up
        assert np.linalg.norm(np.asarray(new.params.fingers[f].root) - true_root) < 1.5


def test_tips_origin_on_an_exact_wrist_is_the_hand():
    params = _hand(0.95)
    pose = HandPose.facing_camera(500.0)
    new = calibrate_hand(_frames(params, pose, 0.0), motion=False, origin="tips")
    assert max(abs(e) for e in _len_err(new, params)) < 0.006
    for f in FINGERS3:
        assert np.linalg.norm(np.subtract(new.params.fingers[f].root, params.fingers[f].root)) < 1.0


def test_a_folded_finger_is_solved_right_with_the_tips_calibration():
    # the calibration of the shifted wrist point; the folded index's true tip (the wrist point shifted the
    # same way, as the tracker's is): the tips calibration gives the joints back, the wrist one does not
    params = _hand(1.0)
    pose = HandPose.facing_camera(450.0)
    frames = _frames(params, pose, 5.0)
    j = constrain({**zero_joints(), "index_mcp_fe": 75.0, "index_pip_fe": 95.0})
    pts = HandModel(params).points(j, pose)
    pts["wrist"] = frames[0]["wrist"]
    err = {}
    for origin in ("wrist", "tips"):
        r = HandSolver(calibrate_hand(frames, motion=False, origin=origin)).solve(pts)
        err[origin] = max(abs(r.joints["index_mcp_fe"] - 75.0), abs(r.joints["index_pip_fe"] - 95.0))
    assert err["wrist"] > 3.0
    assert err["tips"] < 1.5
