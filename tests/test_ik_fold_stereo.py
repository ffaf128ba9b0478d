"""IKConfig.fold_stereo_mm_per_rad: a folded finger's stereo tip solved on both views' rays with the folded posture."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, limit_violations, zero_joints
from test_ik_unreachable import _setup  # the same hand and pose (480 mm from the left camera)

RIGHT_C = np.array([50.0, 0.0, 0.0])  # a 50 mm baseline: 1 px of disparity is ~8 mm of depth here


def _unit(v):
    return v / np.linalg.norm(v)


def _triangulate(o1, d1, o2, d2):
    """The midpoint of the two rays' closest points."""
    b = d1 @ d2
    w0 = o1 - o2
    den = 1.0 - b * b
    t1 = (b * (d2 @ w0) - d1 @ w0) / den
    t2 = ((d2 @ w0) - b * (d1 @ w0)) / den
    return 0.5 * (o1 + t1 * d1 + o2 + t2 * d2)


def _scene(mcp, pip, right_off):
    """The model's points with the index folded (MCP, PIP deg), both views' rays through its tip, the
    right one's 2-D point moved ``right_off`` mm along the baseline (a disparity error), and the
    triangulated (wrong-depth) tip in ``pts``."""
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    seen = tip + np.array([right_off, 0.0, 0.0])
    rays = {"left": (np.zeros(3), _unit(tip)), "right": (RIGHT_C, _unit(seen - RIGHT_C))}
    tri = _triangulate(rays["left"][0], rays["left"][1], rays["right"][0], rays["right"][1])
    return model, pose, cal, dict(pts, index=tri), {"index": rays}, tip


def _across_ray(p, o, d):
    v = p - o
    return float(np.linalg.norm(v - (v @ d) * d))


def _err(r, mcp, pip):
    return max(abs(r.joints["index_mcp_fe"] - mcp), abs(r.joints["index_pip_fe"] - pip))


def test_fold_stereo_is_checked():
    assert IKConfig().fold_stereo_mm_per_rad == 10.0  # on by default
    assert IKConfig.from_dict({"fold_stereo_mm_per_rad": None}).fold_stereo_mm_per_rad is None  # off
    for bad in (0.0, -1.0):
        with pytest.raises(HandmimicError, match="fold_stereo_mm_per_rad"):
            IKConfig(fold_stereo_mm_per_rad=bad)


@pytest.mark.parametrize("mcp,pip", [(75.0, 95.0), (65.0, 85.0), (82.0, 102.0)])
def test_exact_rays_give_the_folded_posture_back(mcp, pip):
    # both rays through the true tip: the two-ray cost is 0 there; the prior (MCP 76.5, PIP 93.5 deg)
    # moves it along the left ray by a few mm (at 50 mm / 480 mm 1 mm off the right ray is ~10 mm of depth)
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, 0.0)
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, fold_prior_pip_gain=1.0, fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0))  # the earlier cost
    s.solve(model.points(zero_joints(), pose))
    r = s.solve(xyz, rays=rays, depth_doubt={"index"})
    assert not limit_violations(r.joints)
    view, solved = r.ray_tips["index"]
    assert view == "both"
    assert min(_across_ray(solved, o, d) for o, d in rays["index"].values()) < 0.3  # on one of the rays
    assert np.linalg.norm(solved - tip) < 7.0
    assert _err(r, mcp, pip) < (1.5 if (mcp, pip) == (75.0, 95.0) else 9.0)
    assert np.linalg.norm(model.points(r.joints, pose)["index"] - solved) < 1e-6  # the solved model's tip


@pytest.mark.parametrize("right_off", [-1.6, 1.6])
def test_a_disparity_error_is_left_to_the_folded_posture(right_off):
    # the right 2-D point ~2 px off along the baseline: the triangulated tip is 15+ mm off in depth and
    # eq. 7 on it is 10+ deg off; the two rays with the folded posture keep the error small
    mcp, pip = 75.0, 95.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, right_off)
    assert np.linalg.norm(xyz["index"] - tip) > 12.0
    out = {}
    for k in (None, 10.0):
        s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=k, fold_prior_pip_gain=1.0, fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0))
        s.solve(model.points(zero_joints(), pose))
        out[k] = s.solve(xyz, rays=rays, depth_doubt={"index"})
    old, new = out[None], out[10.0]
    assert "index" not in old.ray_tips  # off: the triangulated tip, solved exactly
    assert _err(old, mcp, pip) > 8.0
    assert _err(new, mcp, pip) < 6.0
    assert np.linalg.norm(new.ray_tips["index"][1] - tip) < 8.0
    # the other fingers are solved as before
    for n in ("middle_mcp_fe", "middle_pip_fe", "ring_pip_fe", "thumb_mcp_fe"):
        assert new.joints[n] == pytest.approx(old.joints[n], abs=1e-9)


@pytest.mark.parametrize("k, tol", [(10.0, 5.0), (20.0, 6.0)])
def test_a_wide_baseline_keeps_the_stereo_depth(k, tol):
    # the same folded index far from the prior's posture (MCP 45, PIP 60 deg): with a 300 mm baseline the
    # right ray pins the depth, so the solve stays near the truth instead of going to the fist (also with
    # the stronger pull k = 20 of test_ik_fold_stereo_pull.py)
    model, pose, cal = _setup()
    mcp, pip = 45.0, 60.0
    pts = model.points(constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip}), pose)
    tip = np.asarray(pts["index"], float)
    rc = np.array([300.0, 0.0, 0.0])
    rays = {"index": {"left": (np.zeros(3), _unit(tip)), "right": (rc, _unit(tip - rc))}}
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=k, fold_prior_pip_gain=1.0, fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0))
    s.solve(model.points(zero_joints(), pose))
    r = s.solve(pts, rays=rays, depth_doubt={"index"})
    assert _err(r, mcp, pip) < tol


def test_only_fingers_in_doubt_with_two_rays_are_moved():
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, 1.6)
    one = {"index": {"left": rays["index"]["left"]}}
    for doubt, rr in ((None, rays), (set(), rays), ({"middle"}, rays), ({"index"}, one)):
        a, b = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=None)), HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0))
        ra, rb = a.solve(xyz, rays=rr, depth_doubt=doubt), b.solve(xyz, rays=rr, depth_doubt=doubt)
        assert "index" not in rb.ray_tips
        assert rb.joints["index_pip_fe"] == pytest.approx(ra.joints["index_pip_fe"], abs=1e-9)
