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


def _scene(mcp, pip, off, left_off=True):
    """The folded index's true tip and both views' rays through the tip moved by ``off`` (3,) mm (both
    views' 2-D points off the same way: the dark end the trackers find; ``left_off`` False: the left ray
    through the true tip, only the right one off, test_ik_fold_miss.py), the rays' midpoint as its
    stereo tip."""
    model, pose, cal = _setup()
    pts = model.points(constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip}), pose)
    tip = np.asarray(pts["index"], float)
    seen = tip + np.asarray(off, float)
    rays = {"left": (np.zeros(3), _unit(seen if left_off else tip)), "right": (RIGHT_C, _unit(seen - RIGHT_C))}
    xyz = dict(pts, index=_triangulate(rays["left"][0], rays["left"][1], rays["right"][0], rays["right"][1]))
    return model, pose, cal, xyz, {"index": rays}, tip


def _solver(cal, model, pose, **kw):
    kw.setdefault("fold_relax_w", None)  # off unless a test asks
    kw.setdefault("fold_relax_miss_mm", None)  # the fixed weight wherever the search acts unless a test asks
    kw.setdefault("fold_relax_sigma_mm", None)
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
    # on by default since session 23, gated on the trackers' rays' miss; the one-view relax off
    assert IKConfig().fold_relax_w == 0.2 and IKConfig().fold_relax_miss_mm == 0.5
    assert IKConfig().fold_relax_one_view is False and IKConfig().fold_relax_sigma_mm is None
    assert IKConfig.from_dict({"fold_relax_w": 0.2}).fold_relax_w == 0.2
    for bad in (0.0, -1.0, "x", 1e7):
        with pytest.raises(HandmimicError, match="fold_relax_w"):
            IKConfig(fold_relax_w=bad)
    with pytest.raises(HandmimicError, match="fold_relax_one_view"):
        IKConfig(fold_relax_one_view="yes")
    assert IKConfig.from_dict({"fold_relax_miss_mm": 0.5, "fold_relax_sigma_mm": 0.05}).fold_relax_sigma_mm == 0.05
    for bad in (-0.1, "x", 2e3):
        with pytest.raises(HandmimicError, match="fold_relax_miss_mm"):
            IKConfig(fold_relax_miss_mm=bad)
    for bad in (0.0, -1.0, "x", 2e3):
        with pytest.raises(HandmimicError, match="fold_relax_sigma_mm"):
            IKConfig(fold_relax_sigma_mm=bad)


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


ON = dict(fold_relax_w=0.2, fold_relax_sigma_mm=0.05)  # the ray weight from the rays' own miss


def _exact(mcp, pip, rc):
    model, pose, cal = _setup()
    pts = model.points(constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip}), pose)
    tip = np.asarray(pts["index"], float)
    rays = {"index": {"left": (np.zeros(3), _unit(tip)), "right": (rc, _unit(tip - rc))}}
    return model, pose, cal, pts, rays


@pytest.mark.parametrize("mcp,pip", [(45.0, 60.0), (30.0, 45.0), (60.0, 80.0)])
@pytest.mark.parametrize("baseline", [50.0, 131.5])
def test_a_half_folded_finger_from_exact_rays_comes_back(mcp, pip, baseline):
    # exact rays of a finger far from the fold prior's target (76.5 / 93.5): the search alone trades its
    # other ray against the prior (3-9 deg off); with the weight from the rays' miss (0 here: the rays
    # meet) the fit trusts them and gives the posture back within 2 deg, both baselines (the benchmark's
    # rig is 131.5 mm)
    model, pose, cal, pts, rays = _exact(mcp, pip, np.array([baseline, 0.0, 0.0]))
    out, joints = {}, {}
    for name, kw in (("search", {}), ("relax", ON), ("gated", {"fold_relax_w": 0.2, "fold_relax_miss_mm": 0.5})):
        s = _solver(cal, model, pose, **kw)
        r = s.solve(pts, rays=rays, depth_doubt={"index"})
        out[name], joints[name] = max(_err(r, mcp, pip)), r.joints
        assert r.ray_tips["index"][0] == "both"
    assert out["search"] > 3.0
    assert out["relax"] < 2.0
    # the gate (fold_relax_miss_mm): rays that meet keep the search's answer, no pull beyond its own
    assert joints["gated"] == joints["search"]


def test_the_weight_is_the_rays_own_miss():
    # rays 3 mm apart (the right point moved across the epipolar plane): the fit with sigma s is the fit
    # with the fixed weight 1 / (s^2 + miss^2)
    model, pose, cal, xyz, rays, tip = _scene(*TARGET, (0.0, 0.0, 0.0))
    o, d = rays["index"]["right"]
    up = np.cross(d, rays["index"]["left"][1])
    up /= np.linalg.norm(up)
    rays["index"]["right"] = (o, _unit(tip + 3.0 * up - o))
    s = _solver(cal, model, pose, **ON)
    m = fold_relax.miss(s, "index", rays["index"])
    assert 2.5 < m < 3.0  # (3 mm at the tip, seen from the right camera)
    target = (None, math.radians(TARGET[0]), math.radians(TARGET[1]))
    sol = s._solve_fold_stereo("index", rays["index"], s._wrist, target)
    a = fold_relax.relax(s, "index", rays["index"], s._wrist, target, sol, True)
    f = _solver(cal, model, pose, fold_relax_w=1.0 / (0.05 ** 2 + m * m))
    b = fold_relax.relax(f, "index", rays["index"], f._wrist, target, sol, True)
    assert np.allclose(a[0], b[0], atol=1e-9)
    assert abs(a[0][1] - sol[0][1]) > math.radians(0.2)  # (it moved)


def test_the_trackers_own_rays_give_the_miss():
    # the pipeline's rays meet by construction (the matched right point lies on the left point's epipolar
    # line); solver.fold_track_rays (through the right tracker's own point) carries the disagreement
    model, pose, cal, xyz, rays, tip = _scene(*TARGET, (0.0, 0.0, 0.0))
    s = _solver(cal, model, pose, **ON)
    assert fold_relax.miss(s, "index", rays["index"]) < 1e-6
    o, d = rays["index"]["right"]
    up = np.cross(d, rays["index"]["left"][1])
    up /= np.linalg.norm(up)
    seen = tip + 2.0 * up
    s.fold_track_rays = {"index": {"left": rays["index"]["left"], "right": (o, 7.0 * (seen - o))}}  # (any length)
    # the closest distance of the two lines, computed directly
    d1, d2 = rays["index"]["left"][1], _unit(seen - o)
    n = np.cross(d1, d2)
    want = abs((o - np.zeros(3)) @ n) / np.linalg.norm(n)
    assert fold_relax.miss(s, "index", rays["index"]) == pytest.approx(want, abs=1e-6)
    assert want > 1.5
    assert fold_relax.miss(s, "middle", rays["index"]) < 1e-6  # (no tracker rays of that finger: the given ones)


def test_rays_that_meet_keep_the_search_with_the_gate():
    # fold_relax_miss_mm: rays that meet within it keep the search's answer exactly; 3 mm apart, refined
    model, pose, cal, xyz, rays, tip = _scene(*TARGET, (0.0, -4.0, 2.0))
    target = (None, math.radians(TARGET[0]), math.radians(TARGET[1]))
    s = _solver(cal, model, pose, fold_relax_w=0.2, fold_relax_miss_mm=0.5)
    sol = s._solve_fold_stereo("index", rays["index"], s._wrist, target)
    assert fold_relax.relax(s, "index", rays["index"], s._wrist, target, sol, True) is sol
    o, d = rays["index"]["right"]
    up = np.cross(d, rays["index"]["left"][1])
    s.fold_track_rays = {"index": {"left": rays["index"]["left"], "right": (o, _unit(tip + 3.0 * up / np.linalg.norm(up) - o))}}
    out = fold_relax.relax(s, "index", rays["index"], s._wrist, target, sol, True)
    assert out is not sol and abs(out[0][1] - sol[0][1]) > math.radians(0.2)


def test_the_knuckle_search_still_sees_the_two_view_solve():
    # the relax wraps the two-view search; fold_knuckle.solve tells it by its name: with the relax on a
    # knuckle view's fit is the same as with it off (its own search, not the one-ray one)
    from test_ik_fold_knuckle import RAYS_DECIDE
    from test_ik_fold_knuckle import _scene as knuckle_scene

    model, pose, cal, xyz, rays, truth = knuckle_scene(80.0, 100.0, "left")
    got = []
    for kw in ({}, ON):
        s = _solver(cal, model, pose, fold_knuckle=True, **RAYS_DECIDE, **kw)
        s.knuckle_views = {"index": frozenset({"left"})}
        got.append(s.solve(xyz, rays=rays, depth_doubt={"index"}).joints)
    assert got[0] == got[1]
    assert abs(got[1]["index_mcp_fe"] - truth["index_mcp_fe"]) < 1.0


def test_track_rays_take_the_right_trackers_own_point():
    from handmimic.pipeline import track_rays

    class Pipe:
        rig = object()

        @staticmethod
        def _rays(uv):
            return {f: {v: (np.zeros(3), np.array([p[0], p[1], 1.0])) for v, p in views.items()} for f, views in uv.items()}

    uv_only = {"index": {"left": (1.0, 2.0), "right": (3.0, 4.0)}, "middle": {"left": (5.0, 6.0)},
               "thumb": {"left": (1.0, 1.0), "right": (2.0, 2.0)}, "ring": {"left": (7.0, 8.0), "right": (9.0, 9.0)}}
    right = {"index": (3.5, 4.5), "middle": (5.5, 6.5), "thumb": (2.0, 3.0)}
    got = track_rays(Pipe, uv_only, right)
    assert set(got) == {"index"}  # (two views of a long finger with the tracker's own right point)
    assert np.allclose(got["index"]["right"][1], [3.5, 4.5, 1.0]) and np.allclose(got["index"]["left"][1], [1.0, 2.0, 1.0])
    assert track_rays(Pipe, uv_only, None) == {} and track_rays(Pipe, None, right) == {}


@pytest.mark.parametrize("finger", ["index", "middle", "ring"])
def test_the_compiled_fit_reaches_scipys_minimum(finger):
    # hand/fastrelax.py's bounded LM against scipy's least_squares on the same inputs: folds near and far
    # from the target, both views' points off the same way and the right one off across the epipolar
    # plane too, both baselines; the same posture within 0.01 deg and no higher cost
    from handmimic.hand import fastik, fastrelax

    if not (fastrelax.HAVE_NUMBA and fastik.enabled()):
        pytest.skip("numba off: only SciPy's fit runs")
    model, pose, cal = _setup()
    rng = np.random.default_rng(7)
    n = 0
    for mcp, pip in ((76.5, 93.5), (60.0, 80.0), (45.0, 60.0), (85.0, 105.0)):
        for rc in (RIGHT_C, np.array([131.5, 0.0, 0.0])):
            pts = model.points(constrain({**zero_joints(), f"{finger}_mcp_fe": mcp, f"{finger}_pip_fe": pip}), pose)
            tip = np.asarray(pts[finger], float)
            off = rng.uniform(-4.0, 4.0, 3)
            seen = tip + off
            up = np.cross(_unit(seen - rc), _unit(seen))
            rays = {"left": (np.zeros(3), _unit(seen)),
                    "right": (rc, _unit(seen + rng.uniform(-2.0, 2.0) * up / np.linalg.norm(up) - rc))}
            s = _solver(cal, model, pose, fold_relax_w=float(rng.choice([0.05, 0.2, 1.0])))
            target = (None, math.radians(76.5), math.radians(93.5))
            sol = s._solve_fold_stereo(finger, rays, s._wrist, target)
            got = {}
            for fast in (True, False):
                fold_relax._FAST[0] = fast
                try:
                    got[fast] = fold_relax.relax(s, finger, rays, s._wrist, target, sol, True)
                finally:
                    fold_relax._FAST[0] = True
            assert max(abs(a - b) for a, b in zip(got[True][0], got[False][0])) < math.radians(0.01)
            assert np.allclose(got[True][4], got[False][4], atol=0.01)
            n += 1
    assert n == 8


@pytest.mark.parametrize("off", [(-3.0, 3.0, 0.0), (3.0, 3.0, 0.0), (3.0, -3.0, 0.0)])
def test_rays_that_miss_are_refined_past_the_gate(off):
    # test_ik_fold_miss.py's rays (the right point ~4 px off along and across the epipolar line, 75 / 95):
    # they miss by 2.8-3.1 mm, more than the gate's 0.5, so the refinement acts; its worst joint ends
    # within 0.5 deg of the search's (the search's worst 1.6 / 3.0 / 1.6 deg, refined 1.8 / 1.5 / 1.3)
    from test_ik_fold_miss import _scene as miss_scene

    mcp, pip = 75.0, 95.0
    model, pose, cal, xyz, rays, tip = miss_scene(mcp, pip, off)
    got = {}
    for name, kw in (("search", {}), ("gated", {"fold_relax_w": 0.2, "fold_relax_miss_mm": 0.5})):
        s = _solver(cal, model, pose, **kw)
        got[name] = s.solve(xyz, rays=rays, depth_doubt={"index"})
    s = _solver(cal, model, pose)
    assert fold_relax.miss(s, "index", rays["index"]) > 0.5
    assert got["gated"].joints != got["search"].joints
    assert max(_err(got["gated"], mcp, pip)) <= max(_err(got["search"], mcp, pip)) + 0.5
