"""IKConfig.ray_monotone and ray_hold_mm: a long finger's ray solve that ends far off its own ray."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import _K, HandSolver, IKConfig, _Long
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints

# TM seed 1's middle at frame 47 (merged tree 2430751), root frame mm: the left camera's ray through a
# folded tip's wrong 2-D point and the constant-velocity prediction (rad) after a frame that went open
_LENGTHS = (45.05033435728443, 27.03020061437066, 16.017896660367796)
_O = (39.32702511906234, 20.55232476477558, 639.8870557298211)
_D = (-0.10828960938960847, -0.048467532741792725, -0.9929371877254719)
_PRED = (0.0, -0.6886321483503787, -0.7537395541981009)


def _dist(lg, q):
    c = lambda a: (math.cos(a), math.sin(a))  # noqa: E731
    aa, m, p = q
    F = lg.L1 * c(m)[0] + lg.L2 * c(m + p)[0] + lg.L3 * c(m + _K * p)[0]
    G = lg.L1 * c(m)[1] + lg.L2 * c(m + p)[1] + lg.L3 * c(m + _K * p)[1]
    tip = np.array([F * math.cos(aa), -F * math.sin(aa), G])
    v = tip - np.asarray(_O)
    return float(np.linalg.norm(v - (v @ np.asarray(_D)) * np.asarray(_D)))


def test_keys_are_checked():
    assert IKConfig().ray_monotone is True
    assert IKConfig().ray_hold_mm == 3.0
    assert IKConfig.from_dict({"ray_hold_mm": None}).ray_hold_mm is None
    with pytest.raises(HandmimicError, match="ray_hold_mm"):
        IKConfig(ray_hold_mm=0.0)


@pytest.mark.parametrize("maxit", [4, 10])
def test_a_cycling_ray_solve_keeps_its_best_iterate(maxit):
    # undamped Gauss-Newton cycles open -> fist -> curled here and stops on the open posture, 118 mm
    # off the ray it solves for; the curled postures pass within 9 mm of it
    out = {}
    for mono in (False, True):
        lg = _Long("middle", _LENGTHS, IKConfig(max_iterations=maxit, ray_monotone=mono))
        aa, m, p, res, _ = lg.solve_ray(_O, _D, _PRED, (900.0, 1.0, 1.0), maxit, 0.0, lg.p_hi / lg.m_hi)
        assert res == pytest.approx(_dist(lg, (aa, m, p)), abs=1e-6)
        out[mono] = (res, m, p)
    assert out[False][0] > 100.0
    assert out[True][0] < 10.0
    assert math.degrees(out[True][1]) > 60.0 and math.degrees(out[True][2]) > 60.0  # curled, not open


def _setup():
    params = HandParams(side="right")
    pose = HandPose.facing_camera(480.0, roll_deg=12.0, offset=(15.0, -40.0))
    return HandModel(params), pose, HandCalibration(params, pose.R, pose.t)


def test_an_unreachable_folded_tip_whose_ray_misses_the_finger_holds_it():
    # a folded middle (MCP-AA fixed) whose stereo tip is 80 mm too near the camera and 10 mm to the side
    # (a wrong 2-D point): no posture reaches it, and its left ray passes 8+ mm from the finger's plane
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "middle_mcp_fe": 80.0, "middle_pip_fe": 95.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["middle"], float)
    side = pose.R @ model.root_frame("middle")[1][:, 1]  # across the finger's plane
    side -= (side @ tip) * tip / (tip @ tip)
    bad = dict(pts)
    bad["middle"] = (tip + 10.0 * side / np.linalg.norm(side)) * (1.0 - 80.0 / np.linalg.norm(tip))
    out = {}
    for hold in (None, 3.0):
        s = HandSolver(cal, IKConfig(ray_hold_mm=hold))
        for _ in range(3):
            s.solve(pts)
        r = s.solve(bad, depth_doubt={"middle"})
        assert not limit_violations(r.joints)
        out[hold] = r
    e = lambda r: max(abs(r.joints["middle_mcp_fe"] - 80.0), abs(r.joints["middle_pip_fe"] - 95.0))  # noqa: E731
    view, held_tip = out[3.0].ray_tips["middle"]
    assert view == "left"
    assert np.linalg.norm(held_tip - tip) < 1.0  # the previous (true) posture's tip
    assert e(out[3.0]) < 1.0
    assert e(out[None]) > 10.0  # the posture nearest the wrong ray
    assert np.linalg.norm(out[None].ray_tips["middle"][1] - tip) > 10.0
    for n in ("index_mcp_fe", "index_pip_fe", "ring_mcp_fe", "ring_pip_fe"):
        assert out[3.0].joints[n] == pytest.approx(out[None].joints[n], abs=1e-9)
