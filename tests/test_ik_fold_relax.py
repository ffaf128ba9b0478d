"""IKConfig.fold_relax_w (hand/fold_relax.py): the two-view fold search's posture refined off the pinned
ray by a bounded least-squares fit of w sum_v d_v^2 + the fold prior."""
import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand import fold_relax
from handmimic.hand.ik import HandSolver, IKConfig, _chain_end
from handmimic.hand.model import constrain, zero_joints
from test_ik_fold_stereo import RIGHT_C, _triangulate, _unit
from test_ik_unreachable import _setup

TARGET = (76.5, 93.5)  # the default fold prior's index target, 0.85 of the limits (deg)


def _scene(mcp, pip, off):
    """The folded index's true tip and both views' rays through the tip moved by ``off`` (3,) mm (both
    views' 2-D points off the same way: the dark end the trackers find), the rays' midpoint as its
    stereo tip."""
    model, pose, cal = _setup()
    pts = model.points(constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip}), pose)
    tip = np.asarray(pts["index"], float)
    seen = tip + np.asarray(off, float)
    rays = {"left": (np.zeros(3), _unit(seen)), "right": (RIGHT_C, _unit(seen - RIGHT_C))}
    xyz = dict(pts, index=_triangulate(rays["left"][0], rays["left"][1], rays["right"][0], rays["right"][1]))
    return model, pose, cal, xyz, {"index": rays}, tip


def _solver(cal, model, pose, **kw):
    kw.setdefault("fold_relax_w", None)  # off unless a test asks (on by default since session 22)
    s = HandSolver(cal, IKConfig(**kw))
    s.solve(model.points(zero_joints(), pose))
    return s


def _run(mcp, pip, off, **kw):
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, off)
    s = _solver(cal, model, pose, **kw)
    return s.solve(xyz, rays=rays, depth_doubt={"index"}), tip


def _err(r, mcp, pip):
    return abs(r.joints["index_mcp_fe"] - mcp), abs(r.joints["index_pip_fe"] - pip)


def test_the_keys_are_checked():
    assert IKConfig().fold_relax_w is None and IKConfig().fold_relax_one_view is False  # off by default
    assert IKConfig.from_dict({"fold_relax_w": 0.2}).fold_relax_w == 0.2
    for bad in (0.0, -1.0, "x", 1e7):
        with pytest.raises(HandmimicError, match="fold_relax_w"):
            IKConfig(fold_relax_w=bad)
    with pytest.raises(HandmimicError, match="fold_relax_one_view"):
        IKConfig(fold_relax_one_view="yes")


def test_exact_rays_keep_the_true_fold():
    # both rays through the true tip, the truth at the prior's target: nothing to trade, the same posture
    base, tip = _run(*TARGET, (0.0, 0.0, 0.0))
    rel, _ = _run(*TARGET, (0.0, 0.0, 0.0), fold_relax_w=0.2)
    assert max(_err(base, *TARGET)) < 1.0
    assert max(_err(rel, *TARGET)) < 1.0
    assert np.linalg.norm(rel.ray_tips["index"][1] - tip) < 0.5


@pytest.mark.parametrize("off", [(0.0, -4.0, 0.0), (0.0, 4.0, 0.0), (4.0, 0.0, -3.0), (3.0, -3.0, 0.0)])
def test_points_off_the_tip_move_the_mcp_less(off):
    # both views' points 4-5 mm off the true tip (the failing folds' 4-12 px): the pinned ray puts the
    # curled index's MCP off (here 2.6-5.7 deg); refined off the ray (w 0.2), the MCP error shrinks by
    # a third (1.6-3.7 deg) and no joint ends farther off than the search's worst
    base, tip = _run(*TARGET, off)
    rel, _ = _run(*TARGET, off, fold_relax_w=0.2)
    assert base.ray_tips["index"][0] == rel.ray_tips["index"][0] == "both"
    eb, er = _err(base, *TARGET), _err(rel, *TARGET)
    assert eb[0] > 2.0
    assert er[0] < 0.75 * eb[0] and max(er) < max(eb)


def test_the_fit_lowers_its_own_cost():
    model, pose, cal, xyz, rays, tip = _scene(70.0, 100.0, (0.0, -4.0, 2.0))
    s = _solver(cal, model, pose, fold_relax_w=0.2)
    w = s._wrist
    target = (None, math.radians(TARGET[0]), math.radians(TARGET[1]))
    sol = s._solve_fold_stereo("index", rays["index"], w, target)
    out = fold_relax.relax(s, "index", rays["index"], w, target, sol, True)
    local = s._rays_to_root("index", rays["index"], w)
    wm, wp = s._fold_gains("index")
    wf = s.config.fold_stereo_mm_per_rad ** 2 * s._fold_miss_weight(local)
    prior = s._fold_prior_fn(s._long["index"], wf, wm, wp, target[1], target[2])

    def cost(q):
        tip_r = np.asarray(_chain_end(s._long["index"], q))
        c = 0.0
        for o, d in local.values():
            v = tip_r - np.asarray(o)
            c += float(v @ v - (v @ np.asarray(d)) ** 2)
        return 0.2 * c + prior(q[1], q[2])

    assert cost(out[0]) < cost(sol[0]) - 1.0
    assert out[3] == "both"
    assert np.allclose(out[4], s._from_root("index", _chain_end(s._long["index"], out[0]), w), atol=1e-9)


def test_a_gated_one_view_fold_keeps_its_pip_within_the_target():
    # a one-view fold on the two-ray path: the next frame's gate reads the PIP, so a fit that would pass
    # the prior's target (here pulled to 110 deg) stops at it when the search was within it
    model, pose, cal, xyz, rays, tip = _scene(70.0, 108.0, (0.0, 0.0, 0.0))
    s = _solver(cal, model, pose, fold_relax_w=0.2)
    w = s._wrist
    gate = s.config.fold_prior * s._long["index"].p_hi
    sol = ((0.0, math.radians(70.0), gate - math.radians(5.0)), 0.0, 1, "both", tip)
    target = (None, math.radians(70.0), math.radians(110.0))
    free = fold_relax.relax(s, "index", rays["index"], w, target, sol, True)
    assert free[0][2] > gate + math.radians(1.0)
    s._point_rays_f = "index"
    held = fold_relax.relax(s, "index", rays["index"], w, target, sol, True)
    assert held[0][2] <= gate + 1e-9


def test_the_one_ray_search_is_left_unless_asked():
    # rays the stereo checks refused go to the one-ray search (HandSolver._solve_fold): refined only with
    # fold_relax_one_view
    model, pose, cal, xyz, rays, tip = _scene(*TARGET, (0.0, -4.0, 0.0))
    target = (None, math.radians(TARGET[0]), math.radians(TARGET[1]))
    out = {}
    for kw in ({}, {"fold_relax_w": 0.2}, {"fold_relax_w": 0.2, "fold_relax_one_view": True}):
        s = _solver(cal, model, pose, **kw)
        out[len(kw)] = s._fold_inset(s._solve_fold, "index", rays["index"], s._wrist, target)[0]
    assert out[1] == out[0]
    assert abs(out[2][1] - out[0][1]) > math.radians(0.5)
