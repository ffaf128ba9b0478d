"""The ray-based monocular solver (hand/mono.py RayMonoSolver) beside §5's length ratios."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.model import HUMAN_JOINTS, HandModel, HandParams, HandPose, constrain, limit_violations, zero_joints
from handmimic.hand.mono import (
    MonoConfig, MonoSolver, RayMonoSolver, calibrate_mono, fit_mono_fingers, make_mono_solver,
)
from handmimic.pipeline import PipelineConfig

RIG = Rig.ideal(640, 480, baseline_mm=None)
LONG = ("index", "middle", "ring")


def _uv(model, joints, pose):
    return {k: RIG.project(v[None], "left")[0] for k, v in model.points(joints, pose).items()}


def _closing(c):
    """I/M/R along a closing curl (MCP 60 c, PIP 80 c), the thumb a little."""
    j = {**zero_joints()}
    for f in LONG:
        j[f"{f}_mcp_fe"], j[f"{f}_pip_fe"] = 60.0 * c, 80.0 * c
    j["thumb_tm_fe"], j["thumb_mcp_fe"], j["thumb_ip_fe"] = 20.0 * c, 15.0 * c, 15.0 * c
    return constrain(j)


@pytest.fixture()
def hand():
    params = HandParams().scaled(1.05)
    pose = HandPose.facing_camera(480.0, roll_deg=5.0, offset=(0.0, 70.0))
    return HandModel(params), pose, HandCalibration(params)


def _solver(model, pose, cal0, **cfg):
    frames = [_uv(model, zero_joints(), pose)] * 10
    cal = calibrate_mono(frames, RIG, cal0)
    return make_mono_solver(cal, RIG, MonoConfig(method="ray", **cfg), initial_uv=frames)


def test_ray_solver_recovers_a_closing_hand_from_exact_projections(hand):
    model, pose, cal0 = hand
    solver = _solver(model, pose, cal0)
    assert isinstance(solver, RayMonoSolver)
    for _ in range(5):
        r = solver.solve(_uv(model, zero_joints(), pose))
    assert max(abs(v) for v in r.joints.values()) < 1.0
    n = 30
    errs = []
    for k in range(n + 1):
        j = _closing(k / n)
        pts = model.points(j, pose)
        r = solver.solve(_uv(model, j, pose))
        assert not limit_violations(r.joints)
        assert all(math.isfinite(v) for v in r.joints.values())
        assert tuple(r.joints) == HUMAN_JOINTS
        for f in LONG:
            view, tip = r.ray_tips[f]
            assert view == "left"
            # the solved tip lies near the observed ray (the priors pull it off by a little)
            assert np.linalg.norm(RIG.project(tip[None], "left")[0] - _uv(model, j, pose)[f]) < 3.0
        errs += [abs(r.joints[f"{f}_{q}"] - j[f"{f}_{q}"]) for f in LONG for q in ("mcp_fe", "pip_fe")]
    # the closing curl from one view: within a few degrees (median 2, the end 5; the hand's
    # own lengths, exact projections)
    assert np.median(errs) < 3.0
    for f in LONG:
        assert r.joints[f"{f}_mcp_fe"] == pytest.approx(j[f"{f}_mcp_fe"], abs=4.0)
        assert r.joints[f"{f}_pip_fe"] == pytest.approx(j[f"{f}_pip_fe"], abs=7.0)
        assert np.linalg.norm(r.ray_tips[f][1] - pts[f]) < 10.0


def test_palm_follows_a_moving_open_hand(hand):
    model, pose, cal0 = hand
    solver = _solver(model, pose, cal0)
    for k in range(1, 21):  # 1 mm a frame sideways and 0.8 mm a frame away, open fingers
        p = HandPose(pose.R, pose.t + np.array([k * 1.0, 0.0, k * 0.8]))
        r = solver.solve(_uv(model, zero_joints(), p))
    assert solver.palm_fitted
    np.testing.assert_allclose(solver.t, p.t, atol=2.0)
    # without the fit the hand moving away reads as the fingers flexing a little
    held = _solver(model, pose, cal0, ray_palm_fit="none")
    for k in range(1, 21):
        held.solve(_uv(model, zero_joints(), HandPose(pose.R, pose.t + np.array([k * 1.0, 0.0, k * 0.8]))))
    assert np.linalg.norm(held.t - p.t) > 10.0
    assert max(abs(r.joints[f"{f}_{q}"]) for f in LONG for q in ("mcp_fe", "pip_fe")) < 3.0


def test_finger_fit_absorbs_a_default_hands_proportions(hand):
    model, pose, _ = hand
    frames = [_uv(model, zero_joints(), pose)] * 10
    cal = calibrate_mono(frames, RIG)  # the default hand: lengths unknown to the solver
    fitted = fit_mono_fingers(cal, RIG, frames)
    seen = fitted.model.points(zero_joints(), fitted.pose)
    for f in ("thumb",) + LONG:
        assert np.linalg.norm(RIG.project(seen[f][None], "left")[0] - frames[0][f]) < 1.5


def test_the_paper_method_stays_selectable_and_bad_settings_are_refused(hand):
    model, pose, cal0 = hand
    cal = calibrate_mono([_uv(model, zero_joints(), pose)], RIG, cal0)
    assert MonoConfig().method == "paper"
    assert isinstance(make_mono_solver(cal, RIG), MonoSolver)
    assert isinstance(make_mono_solver(cal, RIG, MonoConfig.from_dict({"method": "paper"})), MonoSolver)
    assert isinstance(make_mono_solver(cal, RIG, MonoConfig.from_dict({"method": "ray"})), RayMonoSolver)
    with pytest.raises(HandmimicError, match="method must be one of paper, ray"):
        MonoConfig.from_dict({"method": "rays"})
    with pytest.raises(HandmimicError, match="ray_palm_fit"):
        MonoConfig(ray_palm_fit="both")
    assert PipelineConfig.from_dict({"mono": True, "mono_method": "ray"}).mono_method == "ray"
    assert PipelineConfig.from_dict({}).mono_method == "paper"
    with pytest.raises(HandmimicError, match="mono_method must be 'paper' or 'ray'"):
        PipelineConfig.from_dict({"mono_method": "stereo"})


def test_ray_solver_garbage_and_missing_points(hand):
    model, pose, cal0 = hand
    solver = _solver(model, pose, cal0)
    rng = np.random.default_rng(3)
    inputs = [{}, {"index": (np.nan, 1.0), "thumb": (1e9, -1e9), "wrist": "x"}, {"middle": (0.0, 0.0)},
              {"wrist": (-1e12, 5.0), "ring": (320.0, 240.0)}]
    inputs += [{n: rng.uniform(-200, 800, 2) for n in ("wrist", "thumb") + LONG} for _ in range(20)]
    for uv in inputs:
        r = solver.solve(uv)
        assert all(math.isfinite(v) for v in r.joints.values())
        assert not limit_violations(r.joints)
        assert all(np.all(np.isfinite(t)) for _, t in r.ray_tips.values())


def test_thumb_by_the_paper_curl_or_by_its_ray(hand):
    model, pose, cal0 = hand
    j = {**zero_joints(), "thumb_tm_fe": 27.5, "thumb_mcp_fe": 22.5, "thumb_ip_fe": 20.0}  # half the paper's curl
    for thumb in ("paper", "ray"):
        solver = _solver(model, pose, cal0, ray_thumb=thumb)
        for _ in range(3):
            solver.solve(_uv(model, zero_joints(), pose))
        for k in range(1, 11):
            jj = {n: v * k / 10 for n, v in j.items()}
            r = solver.solve(_uv(model, jj, pose))
        assert ("thumb" in r.ray_tips) == (thumb == "ray")
        assert not limit_violations(r.joints)
        if thumb == "paper":
            assert r.joints["thumb_tm_fe"] == pytest.approx(27.5, abs=3.0)
        else:
            tip = r.ray_tips["thumb"][1]
            assert np.linalg.norm(RIG.project(tip[None], "left")[0] - _uv(model, jj, pose)["thumb"]) < 3.0


def test_a_turn_of_the_open_hand_about_the_view_axis_is_fitted_not_read_as_flexion(hand):
    model, pose, cal0 = hand
    solver = _solver(model, pose, cal0)
    for k in range(1, 16):  # 0.4 deg a frame about the camera's z axis, through the wrist
        g = math.radians(0.4 * k)
        Rz = np.array([[math.cos(g), -math.sin(g), 0], [math.sin(g), math.cos(g), 0], [0, 0, 1.0]])
        r = solver.solve(_uv(model, zero_joints(), HandPose(Rz @ pose.R, pose.t)))
    np.testing.assert_allclose(solver.R, Rz @ pose.R, atol=0.01)
    assert max(abs(r.joints[f"{f}_{q}"]) for f in LONG for q in ("mcp_fe", "pip_fe")) < 3.0
