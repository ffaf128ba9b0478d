"""IKConfig.thumb_ray_conf_r (hand/ik.py ``HandSolver._solve_rays``: each view's ray distance weighed by
that view's 2-D confidence, ``HandSolver.ray_conf``) and pipeline.thumb_view_conf (the confidence from
the thumb's distance to the view's other tips)."""

import types

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import LIMITS, HandModel, HandParams, HandPose, constrain
from handmimic.pipeline import thumb_view_conf
from test_ik_thumb_ray_still import _ray

def _held_still(cfg):
    """A solver of ``cfg`` that has held the thumb still at a small flexion with stereo tips for 6
    frames. Returns (solver, model, pose, base joints, the held tips p0, another reachable posture's
    tips p1)."""
    params = HandParams().scaled(0.95)
    pose = HandPose.facing_camera(450.0, roll_deg=5.0, offset=(50.0, 60.0))
    solver = HandSolver(HandCalibration(params, pose.R, pose.t), cfg)
    model = HandModel(params)
    base = {n: 0.0 for n in LIMITS}
    q0 = constrain({**base, "thumb_tm_fe": 5.0, "thumb_mcp_fe": 5.0, "thumb_ip_fe": 5.0})
    q1 = constrain({**base, "thumb_tm_fe": 25.0, "thumb_mcp_fe": 20.0, "thumb_ip_fe": 20.0})
    p0, p1 = model.points(q0, pose), model.points(q1, pose)
    for _ in range(6):
        solver.solve(dict(p0))
    return solver, model, pose, base, p0, p1


def _solve(key, conf, good):
    """The thumb held still with a 3-D tip for 6 frames, then moved and seen only on rays: ``good``'s
    through its new tip, the other view's through the old one (where the prediction is; the rays pass
    farther apart than ``ray_cap_mm``: a tie at the cap that the prediction breaks). Returns (chosen
    view, the chosen tip's error mm, the rays' closest distance mm)."""
    solver, model, pose, base, p0, p1 = _held_still(IKConfig(thumb_ray_conf_r=key))
    bad = "right" if good == "left" else "left"
    xyz = dict(p1)
    xyz["thumb"] = None
    rays = {"thumb": {good: _ray(p1["thumb"], good), bad: _ray(p0["thumb"], bad)}}
    solver.ray_conf = conf
    r = solver.solve(xyz, rays=rays)
    view, tip = r.ray_tips["thumb"]
    (o1, d1), (o2, d2) = rays["thumb"].values()
    n = np.cross(d1, d2)
    gap = abs(float(np.dot(o1 - o2, n))) / float(np.linalg.norm(n))
    return view, float(np.linalg.norm(tip - p1["thumb"])), gap


@pytest.mark.parametrize("good", ["left", "right"])
def test_the_confident_view_wins_a_tie_at_the_cap(good):
    bad = "right" if good == "left" else "left"
    view, err_off, gap = _solve(None, None, good)
    assert gap > 10.0 and view == bad  # off: the prediction takes the old tip's ray
    view, err, _ = _solve(4.0, {good: 1.0, bad: 0.05}, good)
    assert view == good and err < err_off - 10.0
    view, _, _ = _solve(4.0, {good: 0.05, bad: 1.0}, good)
    assert view == bad
    # no confidence from the pipeline (one view, or none computed): as off
    assert _solve(4.0, None, good)[0] == bad


def test_off_ignores_the_confidence():
    a = _solve(None, {"left": 1.0, "right": 0.05}, "right")
    b = _solve(None, {"left": 0.05, "right": 1.0}, "right")
    assert a[0] == b[0] and a[1] == pytest.approx(b[1], abs=1e-6)


def test_thumb_view_conf_from_the_nearest_other_tip():
    res = types.SimpleNamespace(radius=5.0, points={"index": (100.0, 0.0), "middle": (10.0, 0.0), "ring": None})
    far = types.SimpleNamespace(radius=5.0, points={"index": (100.0, 0.0)})
    none = types.SimpleNamespace(radius=5.0, points={"index": None})
    c = thumb_view_conf({"left": (0.0, 0.0), "right": (0.0, 0.0), "x": (0.0, 0.0)},
                        {"left": res, "right": far, "x": none}, 4.0)
    assert c["left"] == pytest.approx((10.0 / 20.0) ** 2)
    assert c["right"] == 1.0 and c["x"] == 1.0
    # on another tip: small but positive
    on = thumb_view_conf({"left": (10.0, 0.0)}, {"left": res}, 4.0)["left"]
    assert 0 < on < 0.01


@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_the_key_must_be_positive(bad):
    with pytest.raises(HandmimicError):
        IKConfig(thumb_ray_conf_r=bad)


def test_thumb_view_conf_coast_factor():
    meas = types.SimpleNamespace(radius=5.0, points={"index": (100.0, 0.0)}, measured={"thumb": True})
    coasted = types.SimpleNamespace(radius=5.0, points={"middle": (10.0, 0.0)}, measured={"thumb": False})
    c = thumb_view_conf({"left": (0.0, 0.0), "right": (0.0, 0.0)}, {"left": meas, "right": coasted}, None, 0.3)
    assert c == {"left": 1.0, "right": pytest.approx(0.3)}
    c = thumb_view_conf({"right": (0.0, 0.0)}, {"right": coasted}, 4.0, 0.3)
    assert c["right"] == pytest.approx(0.3 * (10.0 / 20.0) ** 2)


@pytest.mark.parametrize("bad", [0.0, 1.5])
def test_the_coast_factor_must_be_in_0_1(bad):
    with pytest.raises(HandmimicError):
        IKConfig(thumb_ray_conf_coast=bad)


def _jump(key):
    """The thumb held still at one posture with stereo tips for 6 frames; then a stereo tip at another
    reachable posture's tip 41 mm away (a disparity error: the right view's point slid), the left ray
    through the true tip, the right ray through the wrong one. Returns the tip's error (mm)."""
    solver, model, pose, base, p0, p1 = _held_still(IKConfig(thumb_max_jump_mm=key))
    xyz = dict(p0)
    xyz["thumb"] = p1["thumb"]
    r = solver.solve(xyz, rays={"thumb": {"left": _ray(p0["thumb"], "left"), "right": _ray(p1["thumb"], "right")}})
    tip = r.ray_tips["thumb"][1] if "thumb" in r.ray_tips else model.points(
        {**base, **{n: r.joints[n] for n in r.joints if n.startswith("thumb")}}, pose)["thumb"]
    return float(np.linalg.norm(np.asarray(tip) - p0["thumb"])), "thumb" in r.ray_tips


def test_a_stereo_thumb_that_jumps_goes_to_its_rays():
    err, on_rays = _jump(15.0)
    assert on_rays and err < 3.0
    err, on_rays = _jump(None)
    assert not on_rays and err > 30.0
    # a jump under the limit keeps the stereo tip
    assert not _jump(60.0)[1]


def test_the_jump_limit_must_be_positive():
    with pytest.raises(HandmimicError):
        IKConfig(thumb_max_jump_mm=0.0)
