"""IKConfig.fold_one_view_flex_deg / fold_one_view_pip_gate: a one-view fold given two rays through its
stereo point (HandSolver.fold_one_view_rays, PipelineConfig.fold_one_view_rays_max) goes to the two-ray
fold solve only while its previous posture is curled, not beyond the fold prior's PIP target, and its
stereo point is reachable; otherwise eq. 7 on the stereo point."""
import numpy as np

from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from test_ik_fold_stereo import _scene


def _solver(cal, **kw):
    return HandSolver(cal, IKConfig(**kw))


def _prev_at(s, model, pose, mcp, pip):
    """One plain solve at the given index posture (the previous frame)."""
    s.solve(model.points(constrain({**zero_joints(), "index_mcp_fe": mcp, "index_pip_fe": pip}), pose))


def test_open_previous_posture_keeps_the_stereo_point():
    model, pose, cal, xyz, rays, tip = _scene(70.0, 85.0, 1.6)  # a disparity error
    s = _solver(cal)
    s.solve(model.points(zero_joints(), pose))  # open hand: a spurious fold flag
    s.fold_one_view_rays = frozenset({"index"})
    r = s.solve(xyz, rays=rays, depth_doubt={"index"})
    assert "index" not in r.ray_tips  # eq. 7 on the stereo point
    # the same inputs without the flag: the two-ray fold solve (a both-views fold)
    s2 = _solver(cal)
    s2.solve(model.points(zero_joints(), pose))
    assert s2.solve(xyz, rays=rays, depth_doubt={"index"}).ray_tips["index"][0] == "both"


def test_curled_previous_posture_goes_to_the_two_ray_solve():
    model, pose, cal, xyz, rays, tip = _scene(70.0, 85.0, 1.6)
    s = _solver(cal)
    _prev_at(s, model, pose, 65.0, 80.0)  # PIP below the prior's target (93.5 deg)
    s.fold_one_view_rays = frozenset({"index"})
    r = s.solve(xyz, rays=rays, depth_doubt={"index"})
    assert r.ray_tips["index"][0] == "both"
    # eq. 7 on the triangulated point is farther from the true tip than the two-ray fold solve
    s3 = _solver(cal)
    _prev_at(s3, model, pose, 65.0, 80.0)
    r3 = s3.solve(xyz, depth_doubt={"index"})
    e3 = np.linalg.norm(model.points(r3.joints, pose)["index"] - tip)
    assert np.linalg.norm(r.ray_tips["index"][1] - tip) < e3


def test_pip_beyond_the_target_keeps_the_stereo_point_unless_the_gate_is_off():
    model, pose, cal, xyz, rays, tip = _scene(70.0, 100.0, 1.6)
    for gate, two_ray in ((True, False), (False, True)):
        s = _solver(cal, fold_one_view_pip_gate=gate)
        _prev_at(s, model, pose, 70.0, 100.0)
        s.fold_one_view_rays = frozenset({"index"})
        r = s.solve(xyz, rays=rays, depth_doubt={"index"})
        assert ("index" in r.ray_tips) == two_ray


def test_unreachable_stereo_point_keeps_the_unreachable_branch():
    model, pose, cal, xyz, rays, tip = _scene(70.0, 85.0, 0.0)
    far = dict(xyz, index=np.asarray(xyz["index"]) * 1.3)  # 140+ mm deeper: no posture reaches it
    s = _solver(cal)
    _prev_at(s, model, pose, 65.0, 80.0)
    s.fold_one_view_rays = frozenset({"index"})
    r = s.solve(far, rays=rays, depth_doubt={"index"})
    assert r.ray_tips["index"][0] == "left"  # the left ray through the stereo tip (max_tip_residual_mm)
