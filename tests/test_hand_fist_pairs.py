"""Two folded fingers' right-view points swapped (hand/fist_pairs.py, ``PipelineConfig.fold_pair_swap``):
the two-ray fold solves' cost tells the swapped pair from the tracked one."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand import fist_pairs
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.pipeline import Pipeline, PipelineConfig

LONG = ("index", "middle", "ring")


def _scene(mcp=(70.0, 78.0, 72.0), pip=(95.0, 88.0, 100.0)):
    """A hand facing the camera at 500 mm (60 mm baseline) with its long fingers folded near (not
    at) the fold prior's posture; returns (pipe-like object, finger -> {view: px})."""
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0, roll_deg=4.0)
    cal = HandCalibration(params, pose0.R, pose0.t)
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    solver = HandSolver(cal)
    j = zero_joints()
    for f, m, p in zip(LONG, mcp, pip):
        j[f"{f}_mcp_fe"], j[f"{f}_pip_fe"], j[f"{f}_dip_fe"] = m, p, p * 2.0 / 3.0
        solver._prev[f] = (0.0, math.radians(m), math.radians(p))
    pts = HandModel(params).points(j, pose0)
    uv = {f: {v: [float(x) for x in rig.project(np.asarray([pts[f]], float), v)[0]] for v in ("left", "right")}
          for f in LONG}
    ns = SimpleNamespace(rig=rig, solver=solver)
    ns._rays = lambda u: Pipeline._rays(ns, u)
    return ns, uv


@pytest.mark.parametrize("pair", [("middle", "ring"), ("index", "middle")])
def test_a_swapped_right_pair_is_swapped_back(pair):
    ns, uv = _scene()
    truth = {f: dict(v) for f, v in uv.items()}
    a, b = pair
    uv[a]["right"], uv[b]["right"] = uv[b]["right"], uv[a]["right"]
    assert fist_pairs.swap_pairs(ns, uv, set(LONG), 20.0) == [pair]
    for f in LONG:
        assert np.allclose(uv[f]["right"], truth[f]["right"])


def test_the_tracked_pairs_are_kept():
    ns, uv = _scene()
    before = {f: dict(v) for f, v in uv.items()}
    assert fist_pairs.swap_pairs(ns, uv, set(LONG), 20.0) == []
    assert uv == before
    # one finger with both views only: nothing to pair
    assert fist_pairs.swap_pairs(ns, {"middle": uv["middle"]}, set(LONG), 20.0) == []


def test_config_key_defaults_and_validates():
    assert PipelineConfig().fold_pair_swap is None
    assert PipelineConfig.from_dict({"fold_pair_swap": 20}).fold_pair_swap == 20.0
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"fold_pair_swap": -1})
