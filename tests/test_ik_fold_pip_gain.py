"""IKConfig.fold_prior_pip_gain (session 10, fold helper): the fold prior's PIP term weighs more than its MCP term."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, limit_violations, zero_joints
from test_ik_unreachable import _setup  # the same hand and pose (480 mm from the left camera)

RIGHT_C = np.array([50.0, 0.0, 0.0])  # a 50 mm baseline, as tests/test_ik_fold_stereo.py


def _unit(v):
    return v / np.linalg.norm(v)


def _solve(gain, mcp, pip, shift_mm, disparity_mm, f="middle"):
    """:func:`_solve_cfg` with the index's own weights off: the gain alone."""
    cfg = IKConfig(fold_prior_pip_gain=gain, fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0)
    return _solve_cfg(cfg, mcp, pip, shift_mm, disparity_mm, f)


def _solve_cfg(cfg, mcp, pip, shift_mm, disparity_mm, f="middle"):
    """Finger ``f`` folded at (MCP, PIP) deg; both views see the same wrong spot ``shift_mm`` along the
    open finger's direction (a consistent pair of a point off the tip), the right view's point also
    ``disparity_mm`` along the baseline. Returns (the solve's joints, the spot, the rays)."""
    model, pose, cal = _setup()
    pts = model.points(constrain({**zero_joints(), f"{f}_mcp_fe": mcp, f"{f}_pip_fe": pip}), pose)
    tip = np.asarray(pts[f], float)
    up = _unit(np.asarray(model.points(zero_joints(), pose)[f], float) - np.asarray(pts["wrist"], float))
    seen = tip + shift_mm * up
    rays = {"left": (np.zeros(3), _unit(seen)),
            "right": (RIGHT_C, _unit(seen + np.array([disparity_mm, 0.0, 0.0]) - RIGHT_C))}
    s = HandSolver(cal, cfg)
    s.solve(model.points(zero_joints(), pose))  # the previous frame: the open hand
    r = s.solve(dict(pts, **{f: seen}), rays={f: rays}, depth_doubt={f})
    return r, seen, rays


def test_fold_prior_pip_gain_is_checked():
    assert IKConfig().fold_prior_pip_gain == 2.0  # on by default
    assert IKConfig.from_dict({"fold_prior_pip_gain": 1.0}).fold_prior_pip_gain == 1.0  # the earlier cost
    assert IKConfig().fold_prior_pip_gain_fingers == ("middle", "ring")
    assert IKConfig.from_dict({"fold_prior_pip_gain_fingers": ["index"]}).fold_prior_pip_gain_fingers == ("index",)
    with pytest.raises(HandmimicError, match="fold_prior_pip_gain_fingers"):
        IKConfig(fold_prior_pip_gain_fingers=("thumb",))
    for bad in (0.0, -1.0):
        with pytest.raises(HandmimicError, match="fold_prior_pip_gain"):
            IKConfig(fold_prior_pip_gain=bad)


@pytest.mark.parametrize("mcp,pip", [(75.0, 95.0), (70.0, 92.0)])
@pytest.mark.parametrize("disparity_mm", [-4.0, 4.0])
def test_a_disparity_error_moves_pip_less(mcp, pip, disparity_mm):
    # a fold near the prior's posture, its 2-D spot 4 mm off the tip in both views and a disparity
    # error on top: the two-ray depth is wrong, and so is PIP; the doubled PIP term halves that error
    old, _, _ = _solve(1.0, mcp, pip, 4.0, disparity_mm)
    new, seen, rays = _solve(2.0, mcp, pip, 4.0, disparity_mm)
    e_old = abs(old.joints["middle_pip_fe"] - pip)
    e_new = abs(new.joints["middle_pip_fe"] - pip)
    assert e_old > 7.0
    assert e_new < 0.75 * e_old
    assert not limit_violations(new.joints)
    view, tip = new.ray_tips["middle"]
    assert view == "both"
    o, d = rays["left"]
    v = tip - o
    assert np.linalg.norm(v - (v @ d) * d) < 3.0  # still on (near) the left view's ray


def test_the_trade_a_shallow_fold_is_pulled_toward_the_target():
    # exact rays through a fold shallower than the target (PIP 81 against 93.5 deg): the stronger PIP
    # term pulls PIP up, by a few degrees more than the earlier cost (the measured trade, ik.py)
    old, _, _ = _solve(1.0, 61.0, 81.0, 0.0, 0.0)
    new, _, _ = _solve(2.0, 61.0, 81.0, 0.0, 0.0)
    assert new.joints["middle_pip_fe"] > old.joints["middle_pip_fe"] + 1.0
    assert abs(new.joints["middle_pip_fe"] - 81.0) < 15.0


def test_fingers_not_in_doubt_are_unchanged():
    model, pose, cal = _setup()
    pts = model.points(constrain({**zero_joints(), "index_mcp_fe": 30.0, "index_pip_fe": 40.0}), pose)
    a = HandSolver(cal, IKConfig(fold_prior_pip_gain=1.0)).solve(pts)
    b = HandSolver(cal, IKConfig(fold_prior_pip_gain=2.0)).solve(pts)
    for n in ("index_mcp_fe", "index_pip_fe", "middle_pip_fe", "ring_mcp_fe"):
        assert b.joints[n] == pytest.approx(a.joints[n], abs=1e-6)


def test_the_gain_applies_to_the_named_fingers_only():
    # the default leaves the index at the earlier cost; naming it applies the gain to it too
    old, _, _ = _solve(1.0, 75.0, 95.0, 4.0, 4.0, f="index")
    model, pose, cal = _setup()
    for fingers, same in ((("middle", "ring"), True), (("index", "middle", "ring"), False)):
        _, seen, rays = _solve(1.0, 75.0, 95.0, 4.0, 4.0, f="index")
        s = HandSolver(cal, IKConfig(fold_prior_pip_gain=2.0, fold_prior_pip_gain_fingers=fingers, fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0))
        s.solve(model.points(zero_joints(), pose))
        pts = model.points(constrain({**zero_joints(), "index_mcp_fe": 75.0, "index_pip_fe": 95.0}), pose)
        r = s.solve(dict(pts, index=seen), rays={"index": rays}, depth_doubt={"index"})
        d = abs(r.joints["index_pip_fe"] - old.joints["index_pip_fe"])
        assert (d < 1e-6) if same else (d > 1.0)
