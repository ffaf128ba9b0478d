"""IKConfig.fold_tip_inset: a folded finger's fold solves fit the point a fraction of the way from the tip
toward the DIP (what the trackers find at a folded cap) and report the full chain's tip."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from test_ik_fold_miss import _solve
from test_ik_fold_stereo import RIGHT_C, _err, _triangulate, _unit
from test_ik_unreachable import _setup


def _scene(mcp, pip, inset):
    """The folded index's true tip and the rays of both views through the point ``inset`` of the way
    from the tip to the DIP (the seen cap); the rays' meeting point as the stereo tip."""
    model, pose, cal = _setup()
    q = constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip})
    ch = model.chain("index", q, pose)
    tip, dip = np.asarray(ch[3], float), np.asarray(ch[2], float)
    seen = tip + inset * (dip - tip)
    rays = {"left": (np.zeros(3), _unit(seen)), "right": (RIGHT_C, _unit(seen - RIGHT_C))}
    pts = model.points(q, pose)
    xyz = dict(pts, index=_triangulate(rays["left"][0], rays["left"][1], rays["right"][0], rays["right"][1]))
    return model, pose, cal, xyz, {"index": rays}, tip


def test_the_key_is_checked():
    assert IKConfig().fold_tip_inset is None or 0 < IKConfig().fold_tip_inset < 1
    assert IKConfig.from_dict({"fold_tip_inset": None}).fold_tip_inset is None
    assert IKConfig.from_dict({"fold_tip_inset": 0.15}).fold_tip_inset == 0.15
    for bad in (0.0, 1.0, -0.2, 1.5):
        with pytest.raises(HandmimicError, match="fold_tip_inset"):
            IKConfig(fold_tip_inset=bad)


@pytest.mark.parametrize("mcp,pip", [(75.0, 95.0), (70.0, 85.0)])
def test_a_cap_seen_toward_the_dip_is_solved_on_the_inset_chain(mcp, pip):
    # both views see the cap 0.3 of the way to the DIP (rays that meet there): the tip chain puts its
    # tip on that point and bends too little or too much; the inset chain finds the posture and reports
    # the true tip
    a = 0.3
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, a)
    plain = _solve(cal, model, pose, xyz, rays, fold_tip_inset=None)
    inset = _solve(cal, model, pose, xyz, rays, fold_tip_inset=a)
    e_in = np.linalg.norm(inset.ray_tips["index"][1] - tip)
    e_pl = np.linalg.norm(plain.ray_tips["index"][1] - tip)
    assert e_in < e_pl
    if (mcp, pip) == (75.0, 95.0):  # near the fold prior's centre; at 70/85 its pull stays (~6 deg, 4.4 mm)
        assert e_in < 0.5 * e_pl
        assert _err(inset, mcp, pip) < 0.5 * _err(plain, mcp, pip)


def test_the_one_view_fold_solve_uses_the_inset_chain_too():
    # no stereo tip: HandSolver._solve_fold on the rays; the full chain's tip comes back, not the inset point
    a = 0.3
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, a)
    xyz = {k: v for k, v in xyz.items() if k != "index"}
    plain = _solve(cal, model, pose, xyz, rays, fold_tip_inset=None)
    inset = _solve(cal, model, pose, xyz, rays, fold_tip_inset=a)
    assert np.linalg.norm(inset.ray_tips["index"][1] - tip) < np.linalg.norm(plain.ray_tips["index"][1] - tip)
    # the solver's own chain is left whole after the solve
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, fold_tip_inset=a))
    s.solve(model.points(zero_joints(), pose))
    s.solve(xyz, rays=rays, depth_doubt={"index"})
    assert s._long["index"].L3 == pytest.approx(HandSolver(cal, IKConfig())._long["index"].L3, abs=1e-9)


def test_exact_tips_are_the_trade():
    # rays through the true tip: the inset chain's end goes there and the tip ends beyond it
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, 0.0)
    plain = _solve(cal, model, pose, xyz, rays, fold_tip_inset=None)
    inset = _solve(cal, model, pose, xyz, rays, fold_tip_inset=0.3)
    assert np.linalg.norm(plain.ray_tips["index"][1] - tip) < np.linalg.norm(inset.ray_tips["index"][1] - tip)


def test_the_fist_key_acts_only_with_every_long_finger_in_doubt():
    with pytest.raises(HandmimicError, match="fold_tip_inset_fist"):
        IKConfig(fold_tip_inset_fist=1.0)
    a = 0.3
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, a)

    def run(doubt, **kw):
        s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, **kw))
        s.solve(model.points(zero_joints(), pose))
        return s.solve(xyz, rays=rays, depth_doubt=doubt)

    fist = {"index", "middle", "ring"}
    plain = run({"index"})
    gated_one = run({"index"}, fold_tip_inset_fist=a)
    gated_fist = run(fist, fold_tip_inset_fist=a)
    inset_fist = run(fist, fold_tip_inset=a)
    for n in ("index_mcp_fe", "index_pip_fe"):
        assert gated_one.joints[n] == pytest.approx(plain.joints[n], abs=1e-6)  # one finger folded: off
        assert gated_fist.joints[n] == pytest.approx(inset_fist.joints[n], abs=1e-6)  # the fist: on
    assert _err(gated_fist, 75.0, 95.0) < 0.5 * _err(plain, 75.0, 95.0)


def test_the_fist_inset_is_on_by_default():
    # session 11: on at 0.15 (its numbers in IKConfig's comment); null turns it off
    assert IKConfig().fold_tip_inset_fist == 0.15
    assert IKConfig().fold_tip_inset is None  # the inset everywhere stays off
    assert IKConfig.from_dict({"fold_tip_inset_fist": None}).fold_tip_inset_fist is None
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, 0.3)
    fist = {"index", "middle", "ring"}

    def run(**kw):
        s = HandSolver(cal, IKConfig(**kw))
        s.solve(model.points(zero_joints(), pose))
        return s.solve(xyz, rays=rays, depth_doubt=fist)

    on, off, explicit = run(), run(fold_tip_inset_fist=None), run(fold_tip_inset_fist=0.15)
    assert on.joints["index_mcp_fe"] == pytest.approx(explicit.joints["index_mcp_fe"], abs=1e-9)
    assert on.joints["index_pip_fe"] == pytest.approx(explicit.joints["index_pip_fe"], abs=1e-9)
    assert _err(on, 75.0, 95.0) < _err(off, 75.0, 95.0)  # the cap seen toward the DIP: nearer the truth
