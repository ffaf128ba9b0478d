"""IKConfig.fold_prior: a folded long finger's depth along its camera ray from the folded posture, not its disparity."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, limit_violations, zero_joints
from test_ik_unreachable import _across, _setup  # the same hand, pose and ray distance


def _index_tip_too_near(model, pose):
    """The model's points with the index folded (MCP 75, PIP 95 deg) and its tip 20 mm too near
    the left camera along its ray: a reachable stereo tip with a wrong depth."""
    pts = model.points(constrain({**zero_joints(), "index_mcp_fe": 75.0, "index_pip_fe": 95.0}), pose)
    tip = np.asarray(pts["index"], float)
    return dict(pts, index=tip - 20.0 * tip / np.linalg.norm(tip))


def _err(r, mcp, pip, f="index"):
    return max(abs(r.joints[f"{f}_mcp_fe"] - mcp), abs(r.joints[f"{f}_pip_fe"] - pip))


def test_fold_prior_is_checked():
    assert IKConfig().fold_prior == 0.85  # on by default
    assert IKConfig.from_dict({"fold_prior": None}).fold_prior is None  # off: the earlier behaviour
    assert IKConfig.from_dict({"fold_prior": 0.85}).fold_prior == 0.85
    for bad in (-0.1, 1.5):
        with pytest.raises(HandmimicError, match="fold_prior"):
            IKConfig(fold_prior=bad)


@pytest.mark.parametrize("depth_err", [-25.0, -12.0, 12.0])
def test_a_folded_tip_with_a_wrong_depth_gets_its_depth_from_the_folded_posture(depth_err):
    # a fist-like index (MCP 75, PIP 95 deg) whose stereo depth is off along the left camera's ray by a
    # disparity error of 1-2 px: reachable, so the exact solve follows it into a wrong posture
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "index_mcp_fe": 75.0, "index_pip_fe": 95.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    bad = dict(pts, index=tip + depth_err * tip / np.linalg.norm(tip))
    out = {}
    for fp in (None, 0.85):
        s = HandSolver(cal, IKConfig(fold_prior=fp, fold_prior_stereo=True))
        s.solve(model.points(zero_joints(), pose))  # the last frame: open (a prediction that is far off)
        out[fp] = s.solve(bad, depth_doubt={"index"})
        assert not limit_violations(out[fp].joints)
    old, new = out[None], out[0.85]
    assert _err(old, 75.0, 95.0) > 8.0
    assert _err(new, 75.0, 95.0) < 8.0
    view, solved = new.ray_tips["index"]
    assert view == "left"
    assert _across(solved, tip) < 1.5  # the measured tip's image position is kept
    assert np.linalg.norm(solved - tip) < 8.0
    assert np.linalg.norm(model.points(new.joints, pose)["index"] - solved) < 1e-6  # the solved model's tip
    # the fingers not in doubt are solved as before
    for n in ("middle_mcp_fe", "middle_pip_fe", "ring_mcp_fe", "ring_pip_fe", "thumb_mcp_fe"):
        assert new.joints[n] == pytest.approx(old.joints[n], abs=1e-9)


def test_only_fingers_in_doubt_are_moved():
    model, pose, cal = _setup()
    bad = _index_tip_too_near(model, pose)
    for doubt in (None, set(), {"middle"}):
        a, b = HandSolver(cal), HandSolver(cal, IKConfig(fold_prior=0.85, fold_prior_stereo=True))
        ra, rb = a.solve(bad, depth_doubt=doubt), b.solve(bad, depth_doubt=doubt)
        assert "index" not in rb.ray_tips
        assert rb.joints["index_pip_fe"] == pytest.approx(ra.joints["index_pip_fe"], abs=1e-9)


def test_fold_prior_stereo_false_keeps_a_reachable_stereo_tip():
    model, pose, cal = _setup()
    bad = _index_tip_too_near(model, pose)
    assert IKConfig().fold_prior_stereo is False  # the default
    a = HandSolver(cal, IKConfig(fold_prior=0.85, fold_prior_stereo=False))
    r = a.solve(bad, depth_doubt={"index"})
    assert "index" not in r.ray_tips
    assert r.residual_mm["index"] < 0.5  # the exact solve of the stereo tip


def test_a_folded_tip_seen_in_both_views_without_a_stereo_point():
    # the tip's 2-D points in both views (they failed the stereo checks), the right one 2.5 mm (~2 px) off
    # along the baseline: the rays still meet, 20 mm from the tip; with the fold prior each view's ray,
    # its depth from the folded posture and the other ray's distance
    model, pose, cal = _setup()
    j = constrain({**zero_joints(), "ring_mcp_fe": 70.0, "ring_pip_fe": 90.0})
    pts = model.points(j, pose)
    tip = np.asarray(pts["ring"], float)
    right_c = np.array([60.0, 0.0, 0.0])
    seen = tip + np.array([2.5, 0.0, 0.0])
    rays = {"ring": {"left": (np.zeros(3), tip / np.linalg.norm(tip)),
                     "right": (right_c, (seen - right_c) / np.linalg.norm(seen - right_c))}}
    xyz = {k: v for k, v in pts.items() if k != "ring"}
    out = {}
    for fp in (None, 0.85):
        s = HandSolver(cal, IKConfig(fold_prior=fp))
        s.solve(model.points(zero_joints(), pose))
        out[fp] = s.solve(xyz, rays=rays, depth_doubt={"ring"})
    new, old = out[0.85], out[None]
    assert "ring" in new.ray_tips
    assert np.linalg.norm(new.ray_tips["ring"][1] - tip) < 8.0
    assert _err(new, 70.0, 90.0, "ring") < 10.0
    assert _err(new, 70.0, 90.0, "ring") < _err(old, 70.0, 90.0, "ring")
