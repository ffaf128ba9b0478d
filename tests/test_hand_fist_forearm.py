"""The held fist palm turned with the forearm (hand/fist_forearm.py, ``PipelineConfig.palm_forearm``,
off by default): the forearm's axis from both views' silhouette edges, and the hook that turns
MapPalm's held orientation with it."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.hand import fist_forearm
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.fist_palm import _axis_angle
from handmimic.hand.model import HandParams, HandPose
from handmimic.hand.palm import MapPalm
from handmimic.pipeline import PipelineConfig
from handmimic.vision.segment import Background


def _deg(a, b):
    return math.degrees(math.acos(float(np.clip(np.dot(a, b), -1.0, 1.0))))


def _cylinder_mask(rig, view, p0, p1, radius):
    """uint8 (H, W) mask of the capsule-free cylinder p0 -> p1 (left camera frame, mm) in ``view``:
    pixels whose ray passes within ``radius`` of the axis segment (exact silhouette)."""
    W, H = rig.size
    u, v = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    uv = np.stack([u.ravel(), v.ravel()], 1)
    x = rig.normalized_points(uv, view)
    R, _ = rig.pose(view)
    C = rig.camera_center(view)
    d = (R.T @ np.hstack([x, np.ones((len(x), 1))]).T).T
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a = (p1 - p0) / np.linalg.norm(p1 - p0)
    w0 = C - p0
    b = d @ a
    dd = w0 @ a
    e = d @ w0
    den = 1.0 - b ** 2
    s = (b * dd - e) / den  # along the ray
    tt = (dd - b * e) / den  # along the axis
    dist = np.linalg.norm(w0[None, :] + s[:, None] * d - tt[:, None] * a[None, :], axis=1)
    inside = (dist < radius) & (tt > 0) & (tt < np.linalg.norm(p1 - p0)) & (s > 0)
    return (inside.reshape(H, W) * 255).astype(np.uint8)


def _scene(turn_deg, axis=(1.0, 0.0, 0.0)):
    """A hand facing the rig (calibrated pose), its forearm a cylinder below the wrist turned
    ``turn_deg`` about ``axis`` (camera frame, through the wrist point)."""
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0, offset=(10.0, -60.0))
    rig = Rig.ideal(640, 480, baseline_mm=80.0)
    Rt = _axis_angle(np.asarray(axis, float) / np.linalg.norm(axis), math.radians(turn_deg)) @ pose0.R
    xc = (params.fingers["index"].root[0] + params.fingers["little"].root[0]) / 2.0
    p0 = Rt @ np.array([xc, -0.2 * 90.0, 0.0]) + pose0.t
    p1 = Rt @ np.array([xc, -params.forearm_length, 0.0]) + pose0.t
    masks = {v: _cylinder_mask(rig, v, p0, p1, 0.85 * params.forearm_radius) for v in ("left", "right")}
    return params, pose0, rig, Rt, masks


@pytest.mark.parametrize("turn,axis", [(0.0, (1, 0, 0)), (5.0, (1, 0, 0)), (-4.0, (0, 0, 1)), (6.0, (1, 0, 1))])
def test_forearm_axis_is_the_cylinders_axis(turn, axis):
    params, pose0, rig, Rt, masks = _scene(turn, axis)
    # the scans are placed with the untouched pose: the measured axis is the image's, not the placement's
    a = fist_forearm.forearm_axis(masks, masks, rig, pose0, params)
    assert a is not None
    assert _deg(a, Rt[:, 1]) < 0.5
    if turn:
        assert _deg(a, pose0.R[:, 1]) > abs(turn) - 1.0


def test_forearm_axis_none_without_a_forearm():
    params, pose0, rig, _, masks = _scene(0.0)
    empty = {v: np.zeros_like(m) for v, m in masks.items()}
    assert fist_forearm.forearm_axis(empty, empty, rig, pose0, params) is None


def test_min_rotation_takes_a_onto_b():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a, b = rng.normal(size=3), rng.normal(size=3)
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        R = fist_forearm.min_rotation(a, b)
        assert np.allclose(R @ a, b, atol=1e-9)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) == pytest.approx(1.0)
        # the smallest turn: its axis is perpendicular to both
        assert np.allclose(R @ np.cross(a, b), np.cross(a, b), atol=1e-9)


def _pipe(turn_deg, axis, lim):
    params, pose0, rig, Rt, masks = _scene(turn_deg, axis)
    cal = HandCalibration(params, pose0.R, pose0.t)
    bg = Background("dark", 127.0)
    tr = SimpleNamespace(bg=bg)
    pipe = SimpleNamespace(rig=rig, palm=MapPalm(cal), left_tracker=tr, right_tracker=tr,
                           config=PipelineConfig(palm_forearm=lim))
    _, _, _, _, masks0 = _scene(0.0)
    pipe._forearm_ref = fist_forearm.reference(pipe, (masks0["left"], masks0["right"]))
    return pipe, pose0, Rt, (masks["left"], masks["right"])


def test_apply_turns_the_held_palm_toward_the_forearm_at_most_lim_a_frame():
    pipe, pose0, Rt, images = _pipe(5.0, (1, 0, 0), 2.0)
    assert pipe._forearm_ref is not None and _deg(pipe._forearm_ref, pose0.R[:, 1]) < 0.5
    held = HandPose(pose0.R.copy(), pose0.t.copy())
    turns = []
    for _ in range(4):
        held = fist_forearm.apply(pipe, held, images)
        turns.append(_deg(held.R[:, 1], Rt[:, 1]))
        assert np.allclose(pipe.palm.R, held.R)
    # 5 deg away: 2 deg a frame, then there (within the measurement's accuracy)
    assert turns[0] == pytest.approx(3.0, abs=0.5)
    assert turns[-1] < 0.5


def test_apply_leaves_a_fitted_palm_alone():
    pipe, pose0, _, images = _pipe(5.0, (1, 0, 0), 2.0)
    pipe.palm.weights = {"index": 1.0, "middle": 1.0}  # this frame's fit used tips
    held = HandPose(pose0.R.copy(), pose0.t.copy())
    out = fist_forearm.apply(pipe, held, images)
    assert out is held


def test_palm_forearm_config():
    assert PipelineConfig().palm_forearm == 1.0 and PipelineConfig.from_dict({}).palm_forearm == 1.0
    assert PipelineConfig.from_dict({"palm_forearm": None}).palm_forearm is None
    assert PipelineConfig.from_dict({"palm_forearm": 1.5}).palm_forearm == 1.5
    with pytest.raises(ValueError, match="palm_forearm"):
        PipelineConfig(palm_forearm=0.0)
