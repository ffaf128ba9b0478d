"""IKConfig.max_tip_residual_mm: a long finger's 3-D tip that no posture reaches is solved on the left camera's ray."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints


def _setup():
    params = HandParams(side="right")
    pose = HandPose.facing_camera(480.0, roll_deg=12.0, offset=(15.0, -40.0))
    return HandModel(params), pose, HandCalibration(params, pose.R, pose.t)


def _across(p, tip):
    """Distance of p from the left camera's ray through tip, mm."""
    u = tip / np.linalg.norm(tip)
    d = p - tip
    return float(np.linalg.norm(d - (d @ u) * u))


def test_max_tip_residual_is_checked():
    with pytest.raises(HandmimicError, match="max_tip_residual_mm"):
        IKConfig(max_tip_residual_mm=0.0)
    with pytest.raises(HandmimicError, match="max_tip_residual_mm"):
        IKConfig(max_tip_residual_mm=-3.0)
    assert IKConfig.from_dict({"max_tip_residual_mm": 15}).max_tip_residual_mm == 15
    assert IKConfig().max_tip_residual_mm == 15.0  # on for the fingers the caller names (depth_doubt)
    assert IKConfig.from_dict({"max_tip_residual_mm": None}).max_tip_residual_mm is None  # the paper's


def test_a_reachable_tip_is_solved_exactly_as_before():
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": 30.0, "index_pip_fe": 60.0,
                   "middle_mcp_fe": 70.0, "middle_pip_fe": 100.0, "ring_mcp_fe": 45.0, "ring_pip_fe": 20.0})
    pts = model.points(j, pose)
    a, b = HandSolver(cal, IKConfig(max_tip_residual_mm=None)), HandSolver(cal, IKConfig(max_tip_residual_mm=5.0))
    ra, rb = a.solve(pts), b.solve(pts, depth_doubt={"index", "middle", "ring"})
    assert not rb.ray_tips
    for n, v in ra.joints.items():
        assert rb.joints[n] == pytest.approx(v, abs=1e-9)
    for f in ("index", "middle", "ring"):
        assert rb.residual_mm[f] < 0.5


def test_a_tip_pushed_behind_the_palm_goes_on_its_left_ray():
    # a folded tip whose stereo depth is 35 mm too deep (the right tracker's folded-tip bias): no posture
    # reaches it (it lies inside the palm); the exact solve clamps MCP and PIP at their limits
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": 70.0, "index_pip_fe": 95.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    bad = dict(pts)
    bad["index"] = tip + 35.0 * tip / np.linalg.norm(tip)
    out = {}
    for lim in (None, 15.0):
        s = HandSolver(cal, IKConfig(max_tip_residual_mm=lim))
        for _ in range(3):
            s.solve(pts)  # held: the prediction is the true posture
        r = s.solve(bad, depth_doubt={"index"})
        out[lim] = r
        assert not limit_violations(r.joints)
    exact, gated = out[None], out[15.0]
    assert exact.residual_mm["index"] > 15.0  # unreachable
    assert not exact.ray_tips
    view, solved = gated.ray_tips["index"]
    assert view == "left"
    assert _across(solved, tip) < 1.0  # on the measured tip's left ray (its image position)
    p = model.points(gated.joints, pose)["index"]
    assert np.linalg.norm(p - solved) < 1e-6  # the recorded tip is the solved model's
    e = lambda r: max(abs(r.joints["index_mcp_fe"] - 70.0), abs(r.joints["index_pip_fe"] - 95.0))  # noqa: E731
    assert e(exact) > 10.0
    assert e(gated) < 3.0
    # the other fingers are untouched
    for n in ("middle_mcp_fe", "middle_pip_fe", "ring_mcp_fe", "ring_pip_fe"):
        assert gated.joints[n] == pytest.approx(exact.joints[n], abs=1e-9)


def test_without_ray_solve_the_gate_does_nothing():
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": 70.0, "index_pip_fe": 95.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    bad = dict(pts, index=tip + 35.0 * tip / np.linalg.norm(tip))
    a = HandSolver(cal, IKConfig(ray_solve=False))
    b = HandSolver(cal, IKConfig(ray_solve=False, max_tip_residual_mm=15.0))
    ra, rb = a.solve(bad), b.solve(bad, depth_doubt={"index"})
    assert not rb.ray_tips
    assert rb.joints == pytest.approx(ra.joints)


def _deep_index(model, pose):
    j = constrain({**zero_joints(), "index_mcp_fe": 70.0, "index_pip_fe": 95.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    return pts, dict(pts, index=tip + 35.0 * tip / np.linalg.norm(tip))


def test_depth_doubt_limits_the_gate_to_the_named_fingers():
    model, pose, cal = _setup()
    pts, bad = _deep_index(model, pose)
    for doubt, gated in ((None, False), ({"index"}, True), ({"middle", "ring"}, False), (set(), False)):
        s = HandSolver(cal, IKConfig(max_tip_residual_mm=15.0))
        s.solve(pts)
        r = s.solve(bad, depth_doubt=doubt)
        assert ("index" in r.ray_tips) == gated


def test_a_sideways_miss_is_not_taken_for_a_wrong_depth():
    # a palm frame turned off the truth moves a curled tip sideways, out of the finger's plane: the exact
    # solve misses it by more than the limit (MCP-AA at its bound), but with MCP-AA free it is reachable,
    # so its stereo point is kept
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": 60.0, "index_pip_fe": 100.0})
    pts = model.points(j, pose)
    s0 = HandSolver(cal)
    root = s0._to_root("index", tuple(pts["index"]), tuple(cal.wrist))
    # the same tip turned 60 deg about the root's z axis (far beyond MCP-AA's limits)
    c, sn = np.cos(np.radians(60.0)), np.sin(np.radians(60.0))
    turned = (c * root[0] - sn * root[1], sn * root[0] + c * root[1], root[2])
    side = s0._from_root("index", turned, tuple(cal.wrist))
    moved = dict(pts, index=side)
    a, b = HandSolver(cal, IKConfig(max_tip_residual_mm=None)), HandSolver(cal, IKConfig(max_tip_residual_mm=5.0))
    ra, rb = a.solve(moved), b.solve(moved, depth_doubt={"index"})
    assert ra.residual_mm["index"] > 5.0  # unreachable as it is
    assert b._in_plane_miss("index", turned, (0.0, 0.0, 0.0)) < 1.0  # reachable with MCP-AA free
    assert not rb.ray_tips
    assert rb.joints == pytest.approx(ra.joints)
