"""The per-frame palm orientation from the open fingers (hand/palm.py)."""

import cv2
import numpy as np

from handmimic.hand.calibration import HandCalibration
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.hand.palm import PalmTracker


def _angle(R1, R2):
    return np.degrees(np.arccos(np.clip((np.trace(R1.T @ R2) - 1) / 2, -1, 1)))


def test_a_rolled_open_hand_gives_its_rotation_and_a_fist_keeps_the_last():
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0)
    cal = HandCalibration(params, pose0.R, pose0.t)
    tracker = PalmTracker(cal, translation="wrist")  # the earlier mode: origin at the wrist point
    model = HandModel(params)
    turn = cv2.Rodrigues(np.radians([3.0, -4.0, 8.0]))[0]
    rolled = HandPose(turn @ pose0.R, pose0.t + [5.0, -3.0, 10.0])
    pts = model.points(zero_joints(), rolled)
    est = tracker.update(pts)
    assert _angle(est.R, rolled.R) < 0.3 and np.allclose(est.t, rolled.t)
    # every finger closed: nothing is observed, the last orientation is kept
    fist = zero_joints()
    for f in ("index", "middle", "ring"):
        fist.update({f"{f}_mcp_fe": 70.0, f"{f}_pip_fe": 90.0, f"{f}_dip_fe": 60.0})
    est2 = tracker.update(model.points(fist, HandPose(pose0.R, rolled.t)))
    assert _angle(est2.R, rolled.R) < 0.3
    # a wildly wrong frame (more than the believable turn) is not taken
    wild = HandPose(cv2.Rodrigues(np.radians([0, 0, 60.0]))[0] @ pose0.R, pose0.t)
    est3 = tracker.update(model.points(zero_joints(), wild))
    assert _angle(est3.R, rolled.R) < 0.3
    assert tracker.update({"index": None}) is None  # no wrist point


def test_fit_mode_takes_the_origin_from_the_open_tips_and_holds_it_through_a_wrist_point_shift():
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0)
    cal = HandCalibration(params, pose0.R, pose0.t)
    tracker = PalmTracker(cal, follow_mm=25.0)  # translation="fit", a wide dead band
    model = HandModel(params)
    turn = cv2.Rodrigues(np.radians([2.0, -3.0, 6.0]))[0]
    moved = HandPose(turn @ pose0.R, pose0.t + [6.0, -4.0, 12.0])
    pts = model.points(zero_joints(), moved)
    # the tracked wrist point 4 mm off while the fingers are open: the tips fix the pose
    est = tracker.update({**pts, "wrist": pts["wrist"] + [0.0, 4.0, 0.0]})
    assert _angle(est.R, moved.R) < 0.5
    assert np.linalg.norm(est.t - moved.t) < 1.5
    # the fingers fold over the palm and the wrist point drifts 23 mm (the palm centre moves): held
    fist = zero_joints()
    for f in ("thumb", "index", "middle", "ring"):
        fist.update({f"{f}_mcp_fe": 70.0, f"{f}_pip_fe": 90.0, f"{f}_dip_fe": 60.0})
    fist.update(thumb_tm_fe=55.0, thumb_mcp_fe=45.0, thumb_ip_fe=40.0)
    fp = model.points(fist, moved)
    est2 = tracker.update({**fp, "wrist": fp["wrist"] + [0.0, 27.0, 0.0]})
    assert np.linalg.norm(est2.t - est.t) < 1e-6 and _angle(est2.R, est.R) < 1e-3
    # a real move of the closed hand (80 mm) is followed, up to the dead band
    far = model.points(fist, HandPose(moved.R, moved.t + [80.0, 0.0, 0.0]))
    est3 = tracker.update({**far, "wrist": far["wrist"] + [0.0, 4.0, 0.0]})
    assert np.linalg.norm(est3.t - (moved.t + [80.0, 0.0, 0.0])) <= tracker.follow_mm + 1e-6
    assert np.linalg.norm(est3.t - (moved.t + [80.0, 0.0, 0.0])) > 5.0
    # without a wrist point the held pose is given
    assert tracker.update({"index": None}) is not None


def test_fit_mode_follows_the_wrist_point_with_its_offset_while_the_fingers_are_closed():
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0)
    cal = HandCalibration(params, pose0.R, pose0.t)
    tracker = PalmTracker(cal)  # the default 4 mm dead band
    model = HandModel(params)
    pts = model.points(zero_joints(), pose0)
    est = tracker.update({**pts, "wrist": pts["wrist"] + [0.0, 3.0, 0.0]})  # the wrist point 3 mm off
    assert np.linalg.norm(est.t - pose0.t) < 1.0
    fist = zero_joints()
    for f in ("thumb", "index", "middle", "ring"):
        fist.update({f"{f}_mcp_fe": 70.0, f"{f}_pip_fe": 90.0, f"{f}_dip_fe": 60.0})
    fist.update(thumb_tm_fe=55.0, thumb_mcp_fe=45.0, thumb_ip_fe=40.0)
    moved = HandPose(pose0.R, pose0.t + [0.0, 0.0, 30.0])
    fp = model.points(fist, moved)
    est2 = tracker.update({**fp, "wrist": fp["wrist"] + [0.0, 3.0, 0.0]})  # same offset: the move is followed
    assert np.linalg.norm(est2.t - moved.t) <= tracker.follow_mm + 1.0
    assert _angle(est2.R, pose0.R) < 0.5



def test_a_residual_bound_keeps_closing_fingers_from_turning_the_palm():
    """I, M and R close together while the palm stays still. Near the open posture each closing
    tip still passes the open tests, and together they look like a palm turn: the plain fit turns
    the palm by > 20 deg. With ``max_residual_mm`` the fit must also put the thumb and the wrist
    point where they are, which leaves the closing fingers out (measured: 24 -> 8 deg)."""
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0)
    cal = HandCalibration(params, pose0.R, pose0.t)
    model = HandModel(params)
    out = {}
    for mr in (None, 3.0):
        tracker = PalmTracker(cal, max_residual_mm=mr)
        for k in range(1, 31):
            j = zero_joints()
            for f in ("index", "middle", "ring"):
                j.update({f"{f}_mcp_fe": 1.5 * k, f"{f}_pip_fe": 2.25 * k, f"{f}_dip_fe": 1.5 * k})
            est = tracker.update(model.points(j, pose0))
        out[mr] = _angle(est.R, pose0.R)
    assert out[None] > 20.0
    assert out[3.0] < 10.0
    # an open hand is still fitted exactly with the bound
    tracker = PalmTracker(cal, max_residual_mm=3.0)
    turn = cv2.Rodrigues(np.radians([3.0, -4.0, 8.0]))[0]
    rolled = HandPose(turn @ pose0.R, pose0.t + [5.0, -3.0, 10.0])
    est = tracker.update(model.points(zero_joints(), rolled))
    assert _angle(est.R, rolled.R) < 0.3 and np.allclose(est.t, rolled.t, atol=0.1)
