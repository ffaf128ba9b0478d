"""The palm in the fist (hand/fist_palm.py, ``PipelineConfig.palm_fist_roll``, off by default): while
MapPalm holds, the folded tips' 2-D points turn the held palm about the viewing ray."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand import fist_palm
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.hand.palm import MapPalm
from handmimic.pipeline import Pipeline, PipelineConfig

LONG = ("index", "middle", "ring")


def _angle(R1, R2):
    return float(np.degrees(np.arccos(np.clip((np.trace(R1.T @ R2) - 1) / 2, -1, 1))))


def _fist(mcp=76.5, pip=93.5):
    j = zero_joints()
    for f in LONG:
        j[f"{f}_mcp_fe"], j[f"{f}_pip_fe"], j[f"{f}_dip_fe"] = mcp, pip, pip * 2.0 / 3.0
    return j


def _scene(turn_deg, axis="view", **cfg):
    """A calibrated hand facing the camera, its folded fingers seen with the palm turned ``turn_deg``
    (about the camera ray through the wrist, or camera y) while MapPalm holds the calibrated
    orientation; returns (pipe-like object, held pose, true R, 2-D points)."""
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0, roll_deg=4.0)
    cal = HandCalibration(params, pose0.R, pose0.t)
    model = HandModel(params)
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    solver = HandSolver(cal)
    j = _fist()
    for f in LONG:
        solver._prev[f] = (0.0, math.radians(j[f"{f}_mcp_fe"]), math.radians(j[f"{f}_pip_fe"]))
    w = np.asarray(pose0.t, float)
    a = w / np.linalg.norm(w) if axis == "view" else np.array([0.0, 1.0, 0.0])
    R_true = fist_palm._axis_angle(a, math.radians(turn_deg)) @ pose0.R
    pts = model.points(j, HandPose(R_true, pose0.t))
    uv = {f: {v: rig.project(np.asarray([pts[f]], float), v)[0] for v in ("left", "right")} for f in LONG}
    ns = SimpleNamespace(rig=rig, solver=solver, palm=MapPalm(cal), config=PipelineConfig(**cfg))
    ns._rays = lambda u: Pipeline._rays(ns, u)
    return ns, HandPose(pose0.R.copy(), pose0.t.copy()), R_true, uv


@pytest.mark.parametrize("turn", [5.0, -3.0])
def test_roll_angle_measures_a_turn_about_the_viewing_ray(turn):
    ns, held, _, uv = _scene(turn, palm_fist_roll=1.0)
    phi = fist_palm.roll_angle(ns.solver, held, uv, ns.rig, list(LONG))
    assert math.degrees(phi) == pytest.approx(turn, abs=0.2)


def test_roll_turns_the_held_palm_toward_the_truth_in_steps():
    """The held palm is 5 deg off; with a 1 deg step per frame the error falls by ~1 deg a frame and
    MapPalm keeps the turned orientation; without the hook (off) it stays 5 deg off."""
    ns, held, R_true, uv = _scene(5.0, palm_fist_roll=1.0, palm_fist_min=2)
    assert _angle(held.R, R_true) == pytest.approx(5.0, abs=0.05)
    pose = held
    errs = []
    for _ in range(6):
        pose = fist_palm.apply(ns, pose, set(LONG), uv)
        errs.append(_angle(pose.R, R_true))
    assert errs[0] == pytest.approx(4.0, abs=0.1)
    assert errs[-1] < 0.3
    assert _angle(ns.palm.R, pose.R) < 1e-9


def test_roll_leaves_a_fitted_palm_and_too_few_folds_alone():
    ns, held, _, uv = _scene(5.0, palm_fist_roll=1.0, palm_fist_min=2)
    ns.palm.weights = {"thumb": 1.0}  # this frame's fit had a tip: not held
    assert fist_palm.apply(ns, held, set(LONG), uv) is held
    ns.palm.weights = {}
    assert fist_palm.apply(ns, held, {"index"}, uv) is held


def test_config_keys_validate_and_default_off():
    cfg = PipelineConfig()
    assert cfg.palm_fist_roll is None and cfg.palm_fist_min == 2
    c = PipelineConfig.from_dict({"palm_fist_roll": 1.0, "palm_fist_min": 3})
    assert (c.palm_fist_roll, c.palm_fist_min) == (1.0, 3)
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"palm_fist_roll": 0})
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"palm_fist_min": 4})
