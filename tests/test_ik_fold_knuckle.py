"""IKConfig.fold_knuckle (hand/fold_knuckle.py): a view whose folded point is the DIP knuckle
(HandSolver.knuckle_views) is fitted by the model's DIP, the other view by the tip."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand import fold_knuckle
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from test_ik_unreachable import _setup  # a hand 480 mm from the left camera

RIGHT_C = np.array([50.0, 0.0, 0.0])


def _unit(v):
    return v / np.linalg.norm(v)


def _scene(mcp, pip, knuckle_view):
    """The index folded (MCP, PIP deg); ``knuckle_view``'s ray through the DIP, the other's through the
    tip; the stereo point is where the two rays pass nearest each other."""
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip})
    pts = model.points(j, pose)
    chain = np.asarray(model.skeleton(j, pose)["index"], float)  # mcp pip dip tip
    dip, tip = chain[2], chain[3]
    seen = {v: (dip if v == knuckle_view else tip) for v in ("left", "right")}
    rays = {"left": (np.zeros(3), _unit(seen["left"])), "right": (RIGHT_C, _unit(seen["right"] - RIGHT_C))}
    return model, pose, cal, dict(pts, index=0.5 * (seen["left"] + seen["right"])), {"index": rays}, j


def _solve(cal, model, pose, xyz, rays, knuckle, **kw):
    s = HandSolver(cal, IKConfig(**kw))
    s.solve(model.points(zero_joints(), pose))
    if knuckle is not None:
        s.knuckle_views = knuckle
    return s.solve(xyz, rays=rays, depth_doubt={"index"})


def test_fold_knuckle_is_checked():
    assert IKConfig().fold_knuckle is False and IKConfig().fold_knuckle_inset == 1.0
    for bad in (0.0, -0.5, 1.5):
        with pytest.raises(HandmimicError, match="fold_knuckle_inset"):
            IKConfig(fold_knuckle_inset=bad)


RAYS_DECIDE = dict(fold_stereo_mm_per_rad=0.5, fold_stereo_miss_mm=None)  # a weak prior: the rays set the posture


@pytest.mark.parametrize("view", ["left", "right"])
@pytest.mark.parametrize("mcp,pip", [(70.0, 95.0), (80.0, 100.0), (85.0, 108.0)])
def test_a_knuckle_view_is_fitted_by_the_dip(view, mcp, pip):
    # one view's point on the DIP: the tip fitted to both rays is tens of deg off; the DIP fitted to that
    # view's ray and the tip to the other's gives the posture back
    model, pose, cal, xyz, rays, truth = _scene(mcp, pip, view)
    old = _solve(cal, model, pose, xyz, rays, None, **RAYS_DECIDE)
    new = _solve(cal, model, pose, xyz, rays, {"index": frozenset({view})}, fold_knuckle=True, **RAYS_DECIDE)
    off = _solve(cal, model, pose, xyz, rays, {"index": frozenset({view})}, **RAYS_DECIDE)  # key off: as before

    def err(r):
        return max(abs(r.joints[k] - truth[k]) for k in ("index_mcp_fe", "index_pip_fe"))

    assert off.joints == old.joints
    assert err(new) < 1.0 and err(old) > 5.0
    tip = np.asarray(model.points(new.joints, pose)["index"])
    assert np.linalg.norm(new.ray_tips["index"][1] - tip) < 1e-6  # the full chain's tip is reported
    # the default prior: the key changes the solve where a view is named, and nothing where none is
    a = _solve(cal, model, pose, xyz, rays, {"index": frozenset({view})}, fold_knuckle=True)
    b = _solve(cal, model, pose, xyz, rays, {}, fold_knuckle=True)
    assert a.joints != b.joints and b.joints == _solve(cal, model, pose, xyz, rays, None).joints


def test_the_model_names_views_only_with_its_key():
    model, pose, cal, xyz, rays, _ = _scene(80.0, 100.0, "left")
    s = HandSolver(cal, IKConfig(fold_knuckle=True, fold_knuckle_cls_p=0.0))
    s.solve(model.points(zero_joints(), pose))
    s.knuckle_log = []
    s.solve(xyz, rays=rays, depth_doubt={"index"})
    (f, p), = s.knuckle_log
    assert f == "index" and set(p) == {"left", "right"} and all(0.0 <= v <= 1.0 for v in p.values())
    s = HandSolver(cal, IKConfig(fold_knuckle=True))
    s.solve(model.points(zero_joints(), pose))
    s.knuckle_log = []
    s.solve(xyz, rays=rays, depth_doubt={"index"})
    assert s.knuckle_log == []


def test_no_knuckle_view_is_the_old_search():
    # fold_knuckle.search with no knuckle view reproduces _solve_fold_stereo / _solve_fold exactly
    model, pose, cal, xyz, rays, _ = _scene(75.0, 95.0, None)
    s = HandSolver(cal, IKConfig())
    s.solve(model.points(zero_joints(), pose))
    w = s._wrist
    tgt = (None, 1.3, 1.6)
    local = s._rays_to_root("index", rays["index"], w)
    for stereo, fn in ((True, s._solve_fold_stereo), (False, s._solve_fold)):
        ref = fn("index", rays["index"], w, tgt)
        got = fold_knuckle.search(s, "index", local, w, tgt, (), None, stereo)
        assert got[1] == ref[0] and got[3] == ref[3]
        assert np.allclose(got[4], ref[4], atol=1e-9)


def test_point_rays_are_left_to_their_own_solve_unless_asked():
    # fold_point_rays' two rays through a one-view fold's stereo point: the knuckle fit only with
    # fold_knuckle_point_rays (CH s4 alternated between PIP 0 and 94 with it)
    from test_ik_fold_point_rays import RIGHT, _folded

    model, pose, cal = _setup()
    pts, _ = _folded(model, pose, 12.0)

    def run(**kw):
        s = HandSolver(cal, IKConfig(fold_point_rays_behind_mm=None, fold_point_rays_open_deg=None, **kw))
        s.right_centre = RIGHT
        s.solve(model.points(zero_joints(), pose))
        j = constrain({**zero_joints(), "index_mcp_fe": 60.0, "index_pip_fe": 70.0})
        s.solve(model.points(j, pose), depth_doubt={"index"})
        s.knuckle_views = {"index": frozenset({"left"})}
        return s.solve(pts, depth_doubt={"index"})

    assert IKConfig().fold_knuckle_point_rays is False
    base = run()
    assert base.ray_tips["index"][0] == "both"  # the two-ray solve on the point's rays
    assert run(fold_knuckle=True).joints == base.joints
    assert run(fold_knuckle=True, fold_knuckle_point_rays=True).joints != base.joints
