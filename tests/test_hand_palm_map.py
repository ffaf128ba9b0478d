"""The MAP palm (hand/palm.py MapPalm, ``palm_method: map``): closing fingers are not read as a palm tilt."""

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.hand.palm import MapPalm, PalmTracker
from handmimic.pipeline import PipelineConfig


def _angle(R1, R2):
    return np.degrees(np.arccos(np.clip((np.trace(R1.T @ R2) - 1) / 2, -1, 1)))


def _closing(k, fingers=("index", "middle", "ring")):
    j = zero_joints()
    for f in fingers:
        j.update({f"{f}_mcp_fe": 1.5 * k, f"{f}_pip_fe": 2.25 * k, f"{f}_dip_fe": 1.5 * k})
    return j


def _setup():
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0, roll_deg=4.0)
    return HandCalibration(params, pose0.R, pose0.t), HandModel(params), pose0


def test_imr_closing_over_a_still_palm_keeps_the_palm_where_the_old_fit_turns_it():
    """Exact points, I+M+R close over 30 frames (MCP 45, PIP 68 deg) with a still palm: the earlier
    PalmTracker turns the palm by > 20 deg (the pitch that explains three tips leaving the plane);
    MapPalm ends within 0.5 deg (its origin within 2 mm), with a transient of < 8 deg while the
    barely closed fingers (MCP < 7 deg) are still in its fit (measured 6.4 at MCP 6 deg)."""
    cal, model, pose0 = _setup()
    old, new = PalmTracker(cal), MapPalm(cal)
    worst = 0.0
    for k in range(1, 31):
        pts = model.points(_closing(k), pose0)
        e_old = old.update(pts)
        e_new = new.update(pts)
        worst = max(worst, _angle(e_new.R, pose0.R))
    assert _angle(e_old.R, pose0.R) > 20.0
    assert worst < 8.0
    assert _angle(e_new.R, pose0.R) < 0.5
    assert np.linalg.norm(e_new.t - pose0.t) < 2.0
    # the closed fingers are gated out; the open thumb is in
    assert new.weights["thumb"] == pytest.approx(1.0)
    assert all(new.weights[f] == 0.0 for f in ("index", "middle", "ring"))


def test_imr_closing_over_a_slowly_drifting_palm_stays_near_the_truth():
    """The renderer's drift (synth/movements.py): the palm turns (here 4 deg) and moves (15 mm) with
    the same min-jerk timing as the fingers. MapPalm ends within 5 deg of the truth (it cannot see the
    drift once the fingers are closed and the thumb alone is open); the old fit ends > 15 deg off."""
    cal, model, pose0 = _setup()
    old, new = PalmTracker(cal), MapPalm(cal)
    axis = np.array([0.6, -0.5, 0.62])
    axis /= np.linalg.norm(axis)
    for k in range(1, 31):
        s = k / 30.0
        s = s ** 3 * (10 - 15 * s + 6 * s ** 2)
        pose = HandPose(cv2.Rodrigues(axis * np.radians(4.0 * s))[0] @ pose0.R, pose0.t + s * np.array([5.0, -6.0, 12.0]))
        pts = model.points(_closing(k), pose)
        e_old, e_new = old.update(pts), new.update(pts)
    assert _angle(e_new.R, pose.R) < 5.0
    assert _angle(e_old.R, pose.R) > 15.0
    assert np.linalg.norm(e_new.t - pose.t) < 10.0


@pytest.mark.parametrize("rot", [(3.0, -4.0, 8.0), (-8.0, 0.0, 0.0), (0.0, 10.0, -5.0)])
def test_a_truly_turning_open_hand_is_followed(rot):
    """All fingers open and the hand turns (roll/yaw, and a pitch backward which no flexion explains):
    the fit follows within the prior's pull (measured 0.9-2.1 deg at 8-11 deg of turn) and the origin
    within 4 mm; without the prior it is the exact rigid fit."""
    cal, model, pose0 = _setup()
    tr = MapPalm(cal)
    turn = cv2.Rodrigues(np.radians(rot))[0]
    for s in np.linspace(0.1, 1.0, 10):  # gradually
        t = cv2.Rodrigues(np.radians(rot) * s)[0]
        pose = HandPose(t @ pose0.R, pose0.t + s * np.array([5.0, -3.0, 10.0]))
        est = tr.update(model.points(zero_joints(), pose))
    assert _angle(est.R, (turn @ pose0.R)) < 2.5
    assert np.linalg.norm(est.t - pose.t) < 4.0
    assert all(v >= 0.5 for v in tr.weights.values())  # every finger in the fit (8 deg back: 0.9)
    # without a prior it is the exact rigid fit
    exact = MapPalm(cal, prior_mm2=0.0).update(model.points(zero_joints(), pose))
    assert _angle(exact.R, pose.R) < 1e-3 and np.linalg.norm(exact.t - pose.t) < 1e-6


def test_folded_flags_leave_a_finger_out_and_no_tip_holds_the_pose():
    cal, model, pose0 = _setup()
    tr = MapPalm(cal)
    pts = model.points(zero_joints(), pose0)
    tr.update(pts, folded={"index"})
    assert "index" not in tr.weights and tr.weights["middle"] == pytest.approx(1.0)
    held = tr.update(pts)
    # nothing seen but the wrist point moved 30 mm: the orientation is held, the origin follows
    # (up to the dead band)
    moved = tr.update({"wrist": pts["wrist"] + [0.0, 0.0, 30.0]})
    assert _angle(moved.R, held.R) < 1e-9
    assert np.linalg.norm(moved.t - (held.t + [0.0, 0.0, 30.0])) <= tr.follow_mm + 1e-6


def test_config_keys_and_errors():
    c = PipelineConfig.from_dict({"palm_method": "map", "palm_gate_mm": 12, "palm_prior_mm2": 100})
    assert (c.palm_method, c.palm_gate_mm, c.palm_prior_mm2) == ("map", 12.0, 100.0)
    assert PipelineConfig().palm_method == "map" and PipelineConfig.from_dict({}).palm_method == "map"
    with pytest.raises(HandmimicError, match="palm_method"):
        PipelineConfig.from_dict({"palm_method": "magic"})
    # a setting of the earlier tracker selects it when no method is given, and is an error with "map"
    assert PipelineConfig.from_dict({"palm_strict": True}).palm_method == "fit"
    assert PipelineConfig(palm_translation="wrist").palm_method == "fit"
    with pytest.raises(HandmimicError, match="palm_max_residual_mm apply to palm_method 'fit' only"):
        PipelineConfig.from_dict({"palm_method": "map", "palm_max_residual_mm": 3})
    with pytest.raises(HandmimicError, match="palm_gate_mm"):
        PipelineConfig.from_dict({"palm_gate_mm": 0})
    cal, _, _ = _setup()
    with pytest.raises(ValueError):
        MapPalm(cal, gate_mm=-1.0)


def test_a_wrong_point_far_behind_the_palm_is_left_out():
    """A 3-D tip 60 mm behind the open plane (a wrong stereo match) no pitch of a few deg explains:
    its weight is 0 and the palm stays put; two such points with the others hidden do not turn it."""
    cal, model, pose0 = _setup()
    tr = MapPalm(cal)
    pts = model.points(zero_joints(), pose0)
    back = -60.0 * pose0.R[:, 2]  # palm -z: away from the palm's front
    est = tr.update({**pts, "index": pts["index"] + back})
    assert tr.weights["index"] == 0.0
    assert _angle(est.R, pose0.R) < 0.5
    est = tr.update({"wrist": pts["wrist"], "index": pts["index"] + back, "middle": pts["middle"] + back})
    assert _angle(est.R, pose0.R) < 0.5
