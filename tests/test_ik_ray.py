"""A finger with a 2-D tip and no 3-D one, solved on that view's camera ray (hand/ik.py, IKConfig.ray_solve)."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import HUMAN_JOINTS, LIMITS, HandModel, HandParams, HandPose, constrain, limit_violations

RIG = Rig.ideal(640, 480, baseline_mm=100.0)
LONG = ("index", "middle", "ring")


def _ray(p_cam, view):
    """The camera ray (left camera frame) through the image of ``p_cam`` in ``view``."""
    uv = RIG.project(np.asarray(p_cam)[None], view)
    x, y = RIG.normalized_points(uv, view)[0]
    R, _ = RIG.pose(view)
    return RIG.camera_center(view), R.T @ np.array([x, y, 1.0])


def _closing(frac, rng=None):
    """The I, M and R fingers part-way closed (frac 0..1 of MCP 75 / PIP 95)."""
    j = {n: 0.0 for n in LIMITS}
    for f in LONG:
        j[f"{f}_mcp_fe"], j[f"{f}_pip_fe"] = 75.0 * frac, 95.0 * frac
    j["index_mcp_aa"], j["ring_mcp_aa"] = -3.0 * frac, 3.0 * frac
    return constrain(j)


def _setup():
    params = HandParams().scaled(0.95)
    pose = HandPose.facing_camera(450.0, roll_deg=5.0, offset=(50.0, 60.0))
    return HandModel(params), pose, HandCalibration(params, pose.R, pose.t)


@pytest.mark.parametrize("views", [("left",), ("right",), ("left", "right")])
def test_a_closing_finger_seen_in_one_view_is_followed_on_its_ray(views):
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    n = 30
    errs, jerr = [], []
    for k in range(n + 1):
        j = _closing(k / n)
        pts = model.points(j, pose)
        xyz = dict(pts)
        rays = None
        if k > 5:  # from here on the middle finger has no 3-D point, only 2-D ones
            xyz["middle"] = None
            rays = {"middle": {v: _ray(pts["middle"], v) for v in views}}
        r = solver.solve(xyz, rays=rays)
        assert not limit_violations(r.joints)
        if k > 5:
            view, tip = r.ray_tips["middle"]
            assert view in (views if len(views) == 1 else views + ("both",))
            errs.append(np.linalg.norm(tip - pts["middle"]))
            jerr.append(max(abs(r.joints[f"middle_{q}"] - j[f"middle_{q}"]) for q in ("mcp_fe", "pip_fe")))
            assert r.iterations["middle"] <= IKConfig().max_iterations
    # one view leaves the tip's depth along the ray to continuity: a few mm; two views pin it
    limit = 1.0 if len(views) == 2 else 12.0
    assert max(errs) < limit, (views, max(errs))
    assert max(jerr) < (1.0 if len(views) == 2 else 20.0)
    # held instead (the paper's behaviour): the finger stays where it was at frame 5
    held = HandSolver(cal, IKConfig(ray_solve=False))
    for k in range(n + 1):
        pts = dict(model.points(_closing(k / n), pose))
        if k > 5:
            rays = {"middle": {v: _ray(pts["middle"], v) for v in views}}
            pts["middle"] = None
        else:
            rays = None
        rh = held.solve(pts, rays=rays)
    assert rh.ray_tips == {}
    assert rh.joints["middle_mcp_fe"] == pytest.approx(75.0 * 5 / n, abs=1e-3)


def test_bad_rays_never_give_nan_or_leave_the_limits():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    rng = np.random.default_rng(3)
    pts = model.points(_closing(0.5), pose)
    solver.solve(pts)
    bad = [(np.zeros(3), np.zeros(3)), (np.zeros(3), np.array([0.0, 0.0, -1.0])),  # zero, pointing backwards
           (np.zeros(3), np.array([math.nan, 0, 1])), (np.array([1e9, 0, 0]), np.array([0.0, 0, 1])), None, "x"]
    for _ in range(40):
        ray = bad[rng.integers(len(bad))] if rng.random() < 0.5 else (rng.normal(0, 300, 3), rng.normal(0, 1, 3))
        r = solver.solve({**pts, "index": None, "thumb": None}, rays={"index": {"left": ray}, "thumb": {"right": ray}})
        assert all(math.isfinite(r.joints[n]) for n in HUMAN_JOINTS)
        assert not limit_violations(r.joints)
        for _, tip in r.ray_tips.values():
            assert np.all(np.isfinite(tip))


def test_the_thumb_is_solved_on_its_ray_too():
    model, pose, cal = _setup()
    solver = HandSolver(cal)
    n = 20
    for k in range(n + 1):
        j = constrain({**{n_: 0.0 for n_ in LIMITS}, "thumb_tm_fe": 50.0 * k / n, "thumb_mcp_fe": 40.0 * k / n,
                       "thumb_ip_fe": 35.0 * k / n})
        pts = model.points(j, pose)
        xyz = dict(pts)
        rays = None
        if k > 3:
            xyz["thumb"] = None
            rays = {"thumb": {v: _ray(pts["thumb"], v) for v in ("left", "right")}}
        r = solver.solve(xyz, rays=rays)
    _, tip = r.ray_tips["thumb"]
    assert np.linalg.norm(tip - pts["thumb"]) < 3.0


def test_ray_settings_are_checked():
    with pytest.raises(HandmimicError):
        IKConfig(ray_prior_mm_per_rad=0.0)
    with pytest.raises(HandmimicError):
        IKConfig(ray_cap_mm=0.0)
    with pytest.raises(HandmimicError):
        IKConfig.from_dict({"ray_max_jump_mm": -1.0})
