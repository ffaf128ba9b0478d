"""The fold prior's shape keys (session 13, prior helper; all off by default): IKConfig.fold_prior_target_deg,
fold_prior_sum_share, fold_prior_depth_share, fold_stereo_agree_share, on the constructed folded index of
test_ik_fold_miss (exact rays or a disparity error, the two-ray fold solve)."""

import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import zero_joints
from test_ik_fold_miss import _scene, _solve
from test_ik_fold_stereo import _err


def test_the_keys_are_checked():
    c = IKConfig()
    assert (c.fold_prior_target_deg, c.fold_prior_sum_share, c.fold_prior_depth_share,
            c.fold_stereo_agree_share) == (None, None, None, None)
    assert IKConfig.from_dict({"fold_prior_target_deg": [70, 82]}).fold_prior_target_deg == (70.0, 82.0)
    for bad in ({"fold_prior_target_deg": [70]}, {"fold_prior_sum_share": 1.5}, {"fold_prior_depth_share": -0.1},
                {"fold_stereo_agree_share": 0.0}, {"fold_stereo_agree_share": 2.0}):
        with pytest.raises(HandmimicError, match=list(bad)[0]):
            IKConfig.from_dict(bad)


def test_zero_shares_are_the_per_angle_cost():
    # the shares' cost function at 0 / 0 charges exactly the earlier per-angle prior
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (2.0, 1.0, 0.0))
    s = HandSolver(cal, IKConfig())
    base = s._fold_prior_fn(s._long["index"], 100.0, 3.0, 4.0, 1.3, 1.6)
    s0 = HandSolver(cal, IKConfig(fold_prior_sum_share=0.0, fold_prior_depth_share=0.0))
    zero = s0._fold_prior_fn(s0._long["index"], 100.0, 3.0, 4.0, 1.3, 1.6)
    for m, p in ((1.0, 1.2), (1.3, 1.6), (0.7, 1.9)):
        assert zero(m, p) == pytest.approx(base(m, p), rel=1e-12)
    a = _solve(cal, model, pose, xyz, rays)
    b = _solve(cal, model, pose, xyz, rays, fold_prior_sum_share=0.0, fold_prior_depth_share=0.0)
    assert a.joints == b.joints


def test_the_sum_share_frees_the_split_of_a_right_sum():
    # a fold with the target's flexion sum (170 deg) split otherwise (MCP 62, PIP 108), exact rays: the
    # sum prior charges nothing for the split, the per-angle prior pulls both angles toward (76.5, 93.5)
    mcp, pip = 62.0, 108.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (0.0, 0.0, 0.0))
    per = _solve(cal, model, pose, xyz, rays)
    s = _solve(cal, model, pose, xyz, rays, fold_prior_sum_share=1.0)
    assert _err(s, mcp, pip) < 0.5 * _err(per, mcp, pip)


def test_the_target_key_moves_the_centre():
    # a shallower fold (67 / 82 deg) with a disparity error: the target at the truth solves nearer it
    mcp, pip = 67.0, 82.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (3.0, 0.0, 0.0))
    fixed = _solve(cal, model, pose, xyz, rays)
    moved = _solve(cal, model, pose, xyz, rays, fold_prior_target_deg=(67.0, 82.0))
    assert _err(moved, mcp, pip) < 0.5 * _err(fixed, mcp, pip)


def test_rays_that_meet_weaken_the_prior_with_the_agree_share():
    # exact rays of a fold shallower than the target: 1 keeps the prior's pull, 0.1 lets the rays decide;
    # with a miss the factor is a + (miss / s)^2
    mcp, pip = 67.0, 82.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (0.0, 0.0, 0.0))
    full = _solve(cal, model, pose, xyz, rays)
    soft = _solve(cal, model, pose, xyz, rays, fold_stereo_agree_share=0.1)
    assert _err(full, mcp, pip) > 2.0
    assert _err(soft, mcp, pip) < 0.5 * _err(full, mcp, pip)
    w = HandSolver(cal, IKConfig(fold_stereo_miss_mm=1.5, fold_stereo_agree_share=0.25))._fold_miss_weight(
        {"left": ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), "right": ((3.0, 0.0, 0.0), (0.0, 0.6, 0.8))})
    assert w == pytest.approx(0.25 + (3.0 / 1.5) ** 2)


def test_the_depth_share_pulls_the_tip_height():
    # the depth prior charges the tip's height over the palm, not the angles: a posture of the
    # target's tip height costs (near) nothing whatever its split
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (0.0, 0.0, 0.0))
    s = HandSolver(cal, IKConfig(fold_prior_depth_share=1.0))
    lg = s._long["index"]
    prior = s._fold_prior_fn(lg, 100.0, 1.0, 2.0, 1.3, 1.6)
    assert prior(1.3, 1.6) == pytest.approx(0.0, abs=1e-12)
    assert prior(1.0, 1.2) > 0.0


def _solve_n(cal, model, pose, xyz, rays, n, **kw):
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, fold_prior_pip_gain=1.0, fold_prior_index_pip_gain=None,
                                 fold_prior_index_mcp_gain=1.0, **kw))
    s.solve(model.points(zero_joints(), pose))
    return s, [s.solve(xyz, rays=rays, depth_doubt={"index"}) for _ in range(n)]


def test_the_adapted_target_follows_the_folds_own_meeting_points():
    # a shallow fold (67 / 82) seen with exact rays for 5 frames: the first two frames keep the fixed
    # target's pull; from the 3rd the target is the run's mean meeting posture (here the truth)
    mcp, pip = 67.0, 82.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (0.0, 0.0, 0.0))
    _, fixed = _solve_n(cal, model, pose, xyz, rays, 5)
    s, ad = _solve_n(cal, model, pose, xyz, rays, 5, fold_prior_adapt=1.0)
    assert _err(ad[1], mcp, pip) == pytest.approx(_err(fixed[1], mcp, pip), abs=1e-9)
    assert _err(fixed[-1], mcp, pip) > 2.0
    assert _err(ad[-1], mcp, pip) < 0.25 * _err(fixed[-1], mcp, pip)
    assert s._adapt["index"][2] == 5
    s.solve(xyz, rays=rays, depth_doubt=set())  # the fold run ends: its postures are forgotten
    assert "index" not in s._adapt
