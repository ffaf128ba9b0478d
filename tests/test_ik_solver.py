"""Constrained IK of §4.1 (eq. 6-9): round trips, limits, garbage input, warm start."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import (
    HUMAN_JOINTS, LIMITS, HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints,
)

LONG = ("index", "middle", "ring")


def _setup(side="right", scale=1.0, roll=12.0):
    params = HandParams(side=side).scaled(scale)
    pose = HandPose.facing_camera(480.0, roll_deg=roll, offset=(15.0, -40.0))
    return HandModel(params), pose, HandCalibration(params, pose.R, pose.t)


def _random_joints(rng):
    return constrain({n: rng.uniform(*LIMITS[n]) for n in LIMITS})


@pytest.mark.parametrize("side", ["right", "left"])
def test_round_trip_long_fingers_exact_from_a_perturbed_start(side):
    model, pose, cal = _setup(side, 1.08)
    solver = HandSolver(cal)
    rng = np.random.default_rng(0)
    for _ in range(150):
        j = _random_joints(rng)
        solver.reset()
        start = constrain({n: v + rng.normal(0, 8) for n, v in j.items()})
        solver.solve(model.points(start, pose))  # the previous frame: a nearby posture
        r = solver.solve(model.points(j, pose))
        for f in LONG:
            assert r.joints[f"{f}_mcp_fe"] == pytest.approx(j[f"{f}_mcp_fe"], abs=1e-3)
            assert r.joints[f"{f}_pip_fe"] == pytest.approx(j[f"{f}_pip_fe"], abs=1e-3)
            assert r.joints[f"{f}_dip_fe"] == pytest.approx(2 / 3 * r.joints[f"{f}_pip_fe"], abs=1e-9)
            # AA is observable where the tip does not project onto the root
            o, A = model.root_frame(f)
            p = A.T @ (model.points(j)[f] - o)
            if math.hypot(p[0], p[1]) > 0.2 * sum(model.params.fingers[f].lengths):
                assert r.joints[f"{f}_mcp_aa"] == pytest.approx(j[f"{f}_mcp_aa"], abs=1e-3)
            assert r.residual_mm[f] < 1.5
        assert r.residual_mm["thumb"] < 0.2  # 4 joints, 3 coordinates: the tip, not the joints, is unique
        assert max(r.iterations.values()) <= 10
        assert not limit_violations(r.joints)


def test_round_trip_thumb_joints_back_along_a_smooth_motion():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    target = {"thumb_tm_fe": 55.0, "thumb_mcp_aa": 3.0, "thumb_mcp_fe": 45.0, "thumb_ip_fe": 40.0}
    for a in np.linspace(0, 1, 30):
        j = zero_joints()
        j.update({k: a * v for k, v in target.items()})
        r = solver.solve(model.points(j, pose))
        assert r.residual_mm["thumb"] < 0.05
    # 4 joints for 3 coordinates: the tip is exact, the split between MCP and IP
    # flexion is not observable (it drifts along the null space); TM-FE stays close
    assert r.joints["thumb_tm_fe"] == pytest.approx(target["thumb_tm_fe"], abs=6.0)
    assert r.joints["thumb_mcp_fe"] + r.joints["thumb_ip_fe"] == pytest.approx(85.0, abs=10.0)


def test_outputs_are_the_design_joints_in_degrees_within_limits():
    model, pose, cal = _setup()
    r = HandSolver(cal).solve(model.points(zero_joints(), pose))
    assert tuple(r.joints) == HUMAN_JOINTS
    assert all(abs(v) < 1e-6 for v in r.joints.values())
    assert r.joints["middle_mcp_aa"] == 0.0


@pytest.mark.parametrize("garbage", [
    {"index": [1e5, -3e5, 2e6], "thumb": [0.0, 0.0, 0.0], "middle": [np.nan, 1, 2], "ring": None},
    {"index": [np.inf, 0, 0], "thumb": "not a point", "wrist": [1e9, 0, 0]},
    {},
    {"index": [0.0, 0.0, 0.0], "middle": [0.0, 0.0, 0.0], "ring": [0.0, 0.0, 0.0], "thumb": [0.0, 0.0, 1e-9]},
])
def test_garbage_input_never_gives_nan_or_leaves_the_limits(garbage):
    _, _, cal = _setup()
    solver = HandSolver(cal)
    for _ in range(3):
        r = solver.solve(garbage)
        assert all(math.isfinite(v) for v in r.joints.values())
        assert not limit_violations(r.joints)
        assert all(v is None or math.isfinite(v) for v in r.residual_mm.values())
        assert max(r.iterations.values()) <= 10


def test_random_points_around_the_hand_stay_in_limits():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    rng = np.random.default_rng(3)
    centre = pose.t
    for _ in range(300):
        xyz = {n: centre + rng.normal(0, 150, 3) for n in ("thumb", "index", "middle", "ring", "wrist")}
        r = solver.solve(xyz)
        assert all(math.isfinite(v) for v in r.joints.values())
        assert not limit_violations(r.joints)


def test_missing_point_keeps_the_previous_joints():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    j = zero_joints()
    j.update(index_mcp_fe=40.0, index_pip_fe=60.0)
    r1 = solver.solve(model.points(constrain(j), pose))
    pts = model.points(zero_joints(), pose)
    pts["index"] = None
    r2 = solver.solve(pts)
    assert r2.joints["index_mcp_fe"] == pytest.approx(r1.joints["index_mcp_fe"])
    assert r2.residual_mm["index"] is None and r2.iterations["index"] == 0


def test_the_hand_frame_follows_the_wrist():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    j = constrain({**zero_joints(), "ring_mcp_fe": 30.0, "ring_pip_fe": 45.0})
    moved = HandPose(pose.R, pose.t + np.array([30.0, -20.0, 50.0]))
    r = solver.solve(model.points(j, moved))
    assert r.joints["ring_mcp_fe"] == pytest.approx(30.0, abs=1e-3)
    assert r.joints["ring_pip_fe"] == pytest.approx(45.0, abs=1e-3)


def test_palm_override_for_a_turning_hand():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    c, s = math.cos(0.5), math.sin(0.5)
    turned = HandPose(pose.R @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), pose.t)
    j = constrain({**zero_joints(), "index_mcp_fe": 20.0, "index_pip_fe": 70.0})
    r = solver.solve(model.points(j, turned), palm=turned)
    assert r.joints["index_mcp_fe"] == pytest.approx(20.0, abs=1e-3)


def test_config_rejects_bad_values():
    with pytest.raises(HandmimicError, match="max_iterations"):
        IKConfig(max_iterations=0)
    with pytest.raises(HandmimicError, match="unknown key"):
        IKConfig.from_dict({"max_iter": 3})
    assert IKConfig.from_dict({"max_iterations": 5}).max_iterations == 5
