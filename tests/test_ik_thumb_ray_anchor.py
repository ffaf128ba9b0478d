"""IKConfig.thumb_ray_anchor / thumb_ray_own_mm (hand/ik.py ``HandSolver._solve_rays``, session 24): the thumb on
two views' rays that disagree, its candidates pulled toward the previous frame's output tip
(``HandSolver.thumb_prev_xyz``, set by the pipeline) instead of the constant-velocity prediction, and a
candidate its chain cannot bring onto its own ray left out."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import IKConfig
from test_ik_thumb2_ray_conf import _held_still
from test_ik_thumb_ray_still import _ray


def _off():
    """The keys off (on by default since session 24)."""
    return IKConfig(thumb_ray_anchor=None, thumb_ray_own_mm=None)


def _solve(cfg, good, prev=None, bad_point=None):
    """The thumb held still at p0 for 6 frames (stereo tips), then seen on rays only: ``good``'s through the
    new tip p1, the other view's through p0 (where the prediction is), or through ``bad_point`` (mm, camera
    frame). ``prev``: "p0" / "p1" / a point / None, the solver's ``thumb_prev_xyz``. Returns (chosen view,
    the chosen tip's error to p1 mm, the solver, p0, p1)."""
    solver, model, pose, base, p0, p1 = _held_still(cfg)
    bad = "right" if good == "left" else "left"
    xyz = dict(p1)
    xyz["thumb"] = None
    far = p0["thumb"] if bad_point is None else np.asarray(bad_point, float)
    rays = {"thumb": {good: _ray(p1["thumb"], good), bad: _ray(far, bad)}}
    solver.thumb_prev_xyz = {"p0": p0["thumb"], "p1": p1["thumb"], None: None}.get(prev, prev) \
        if prev is None or isinstance(prev, str) else np.asarray(prev, float)
    r = solver.solve(xyz, rays=rays)
    view, tip = r.ray_tips["thumb"]
    return view, float(np.linalg.norm(tip - p1["thumb"])), solver, p0, p1


@pytest.mark.parametrize("good", ["left", "right"])
def test_the_previous_output_tip_breaks_the_tie(good):
    bad = "right" if good == "left" else "left"
    view, err_off, *_ = _solve(_off(), good, prev="p1")
    assert view == bad and err_off > 10.0  # off: the prediction (the held p0) takes the old tip's ray
    cfg = IKConfig(thumb_ray_anchor=0.2, thumb_ray_own_mm=None)
    view, err, solver, *_ = _solve(cfg, good, prev="p1")
    assert view == good and err < err_off - 10.0
    assert solver.thumb_anchor_stats == [1, 1]  # one solve on two rays, its view changed
    # the previous output at p0: the anchor agrees with the prediction
    view, _, solver, *_ = _solve(cfg, good, prev="p0")
    assert view == bad and solver.thumb_anchor_stats == [1, 0]
    # no previous output (the first solved frame, or the pipeline without the key): as off
    view, err_none, solver, *_ = _solve(cfg, good, prev=None)
    assert view == bad and err_none == pytest.approx(err_off, abs=1e-9)
    assert not hasattr(solver, "thumb_anchor_stats")


def test_one_ray_is_left_alone():
    def one(cfg, prev):
        solver, model, pose, base, p0, p1 = _held_still(cfg)
        xyz = dict(p1)
        xyz["thumb"] = None
        solver.thumb_prev_xyz = prev
        r = solver.solve(xyz, rays={"thumb": {"left": _ray(p1["thumb"], "left")}})
        return r.ray_tips["thumb"][1], r.joints

    tip0, j0 = one(_off(), None)
    tip1, j1 = one(IKConfig(thumb_ray_anchor=5.0, thumb_ray_own_mm=0.0), np.array([0.0, 0.0, 300.0]))
    assert np.allclose(tip0, tip1, atol=1e-12) and j0 == j1


def _miss(p, ray):
    o, d = (np.asarray(v, float) for v in ray)
    d = d / np.linalg.norm(d)
    w = np.asarray(p, float) - o
    return float(np.linalg.norm(w - d * float(w @ d)))


def test_an_unreachable_ray_is_left_out():
    # the bad view's ray through a point 120 mm beside the hand: the thumb's chain cannot reach it
    _, _, _, _, p0, p1 = _held_still(_off())
    bad_point = p0["thumb"] + np.array([0.0, -120.0, 0.0])
    # the unreachable ray's own candidate (one ray): its tip stays far off that ray
    s2, *_ = _held_still(_off())
    xyz = dict(p1)
    xyz["thumb"] = None
    ray = _ray(bad_point, "right")
    tip_bad = s2.solve(xyz, rays={"thumb": {"right": ray}}).ray_tips["thumb"][1]
    assert _miss(tip_bad, ray) > 3.0
    # the anchor on that candidate's tip: the pull alone takes the unreachable ray
    view, *_ = _solve(IKConfig(thumb_ray_anchor=5.0, thumb_ray_own_mm=None), "left", prev=tip_bad, bad_point=bad_point)
    assert view == "right"
    # with the own-ray limit it is left out
    view, *_ = _solve(IKConfig(thumb_ray_anchor=5.0, thumb_ray_own_mm=3.0), "left", prev=tip_bad, bad_point=bad_point)
    assert view == "left"


@pytest.mark.parametrize("key", ["thumb_ray_anchor", "thumb_ray_own_mm"])
def test_the_keys_must_not_be_negative(key):
    with pytest.raises(HandmimicError):
        IKConfig(**{key: -0.1})
    IKConfig(**{key: 0.0})
    IKConfig(**{key: None})


def test_the_defaults_are_on():
    cfg = IKConfig()
    assert (cfg.thumb_ray_anchor, cfg.thumb_ray_own_mm) == (0.2, 3.0)
