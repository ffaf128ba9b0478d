"""IKConfig.fold_point_rays (hand/fold_point_rays.py): a folded long finger whose only evidence is a
stereo point (no two-view rays: a one-view fold in the fist) gets the two rays through that point and the
two-ray fold solve instead of eq. 7 on the point."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError

from handmimic.hand import fold_point_rays
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from test_ik_unreachable import _setup  # the same hand, pose and calibration

RIGHT = (56.0, 0.0, 0.0)


def _folded(model, pose, front_mm):
    """The model's points with the index folded at the fold prior's target (MCP 76.5, PIP 93.5 deg) and
    its stereo point ``front_mm`` nearer the left camera along its ray (the correlated surface: the DIP
    knuckle in front of a hidden tip), and the true tip."""
    j = constrain({**zero_joints(), "index_mcp_fe": 76.5, "index_pip_fe": 93.5})
    pts = model.points(j, pose)
    tip = np.asarray(pts["index"], float)
    return dict(pts, index=tip - front_mm * tip / np.linalg.norm(tip)), tip


def _run(cal, model, pose, pts, on, doubt=("index",), rays=None, centre=RIGHT, prev=(60.0, 70.0)):
    """(the plain mechanism: no behind rule, no open gate)"""
    s = HandSolver(cal, IKConfig(fold_point_rays=on, fold_point_rays_behind_mm=None, fold_point_rays_open_deg=None))
    if centre is not None:
        s.right_centre = centre
    s.solve(model.points(zero_joints(), pose))
    j = constrain({**zero_joints(), "index_mcp_fe": prev[0], "index_pip_fe": prev[1]})
    s.solve(model.points(j, pose), depth_doubt=set(doubt))  # curling
    return s.solve(pts, rays=rays, depth_doubt=set(doubt))


def test_the_keys():
    c = IKConfig()  # on by default: behind the point, only where eq. 7 would open the finger
    assert c.fold_point_rays is True and c.fold_point_rays_behind_mm == 0.0 and c.fold_point_rays_open_deg == 90.0
    assert IKConfig.from_dict({"fold_point_rays": False}).fold_point_rays is False
    assert IKConfig.from_dict({"fold_point_rays_open_deg": None}).fold_point_rays_open_deg is None
    for bad in (dict(fold_point_rays_behind_mm=80.0), dict(fold_point_rays_open_deg=0.0)):
        with pytest.raises(HandmimicError, match=next(iter(bad))):
            IKConfig(**bad)


def test_the_rays_pass_through_the_point_from_both_camera_centres():
    s = HandSolver.__new__(HandSolver)
    s.right_centre = RIGHT
    pt = (10.0, -5.0, 600.0)
    rays, added = fold_point_rays.point_rays(s, "index", pt, None, {"index"})
    assert added
    for view, o in (("left", (0.0, 0.0, 0.0)), ("right", RIGHT)):
        ro, d = rays["index"][view]
        assert ro == pytest.approx(o)
        v = np.asarray(pt) - np.asarray(o)
        assert np.asarray(d) == pytest.approx(v / np.linalg.norm(v))
    # not in doubt, already two rays, no right camera: unchanged
    assert fold_point_rays.point_rays(s, "index", pt, None, set()) == (None, False)
    two = {"index": {"left": 1, "right": 2}}
    assert fold_point_rays.point_rays(s, "index", pt, two, {"index"}) == (two, False)
    s.right_centre = None
    assert fold_point_rays.point_rays(s, "index", pt, None, {"index"}) == (None, False)


def test_a_stereo_only_fold_point_in_front_goes_to_the_two_ray_solve():
    model, pose, cal = _setup()
    pts, tip = _folded(model, pose, 15.0)
    off = _run(cal, model, pose, pts, False)
    on = _run(cal, model, pose, pts, True)
    e_off = np.linalg.norm(model.points(off.joints, pose)["index"] - tip)
    e_on = np.linalg.norm(model.points(on.joints, pose)["index"] - tip)
    assert "index" not in off.ray_tips and e_off > 10.0  # eq. 7 follows the point in front
    assert on.ray_tips["index"][0] == "both"
    assert e_on < 0.5 * e_off
    assert on.joints["index_pip_fe"] > off.joints["index_pip_fe"] + 5.0  # the deeper fold
    for n in ("middle_mcp_fe", "ring_pip_fe", "thumb_mcp_fe"):
        assert on.joints[n] == pytest.approx(off.joints[n], abs=1e-9)


def test_left_alone_outside_its_case():
    model, pose, cal = _setup()
    pts, tip = _folded(model, pose, 15.0)
    # not in depth doubt, or no right camera known: eq. 7 as before
    for kw in (dict(doubt=()), dict(centre=None)):
        a = _run(cal, model, pose, pts, False, **kw)
        b = _run(cal, model, pose, pts, True, **kw)
        assert b.joints == pytest.approx(a.joints, abs=1e-9) and b.ray_tips.keys() == a.ray_tips.keys()
    # an open previous posture: fold_one_view_rays' flex gate keeps eq. 7
    a = _run(cal, model, pose, pts, False, prev=(5.0, 5.0))
    b = _run(cal, model, pose, pts, True, prev=(5.0, 5.0))
    assert "index" not in b.ray_tips and b.joints == pytest.approx(a.joints, abs=1e-9)


def test_behind_rule():
    pt = (0.0, 0.0, 600.0)
    assert fold_point_rays.behind(pt, (1.0, 0.0, 603.0), 0.0)
    assert not fold_point_rays.behind(pt, (1.0, 0.0, 598.0), 0.0)
    assert fold_point_rays.behind(pt, (1.0, 0.0, 598.0), -3.0)
    model, pose, cal = _setup()
    pts, tip = _folded(model, pose, 15.0)
    on = _run(cal, model, pose, pts, True)
    assert on.ray_tips["index"][0] == "both"  # its tip lies behind the point in front
    s = HandSolver(cal, IKConfig(fold_point_rays=True, fold_point_rays_behind_mm=0.0, fold_point_rays_open_deg=None))
    s.right_centre = RIGHT
    s.solve(model.points(zero_joints(), pose))
    s.solve(model.points(constrain({**zero_joints(), "index_mcp_fe": 60.0, "index_pip_fe": 70.0}), pose),
            depth_doubt={"index"})
    kept = s.solve(pts, depth_doubt={"index"})
    assert kept.ray_tips["index"][0] == "both"
    # a point BEHIND the true tip: the two-ray solve would bring the tip forward, the rule keeps eq. 7
    far = dict(pts, index=tip + 15.0 * tip / np.linalg.norm(tip))
    for margin, taken in ((None, True), (0.0, False)):
        s = HandSolver(cal, IKConfig(fold_point_rays=True, fold_point_rays_behind_mm=margin, fold_point_rays_open_deg=None))
        s.right_centre = RIGHT
        s.solve(model.points(zero_joints(), pose))
        s.solve(model.points(constrain({**zero_joints(), "index_mcp_fe": 60.0, "index_pip_fe": 70.0}), pose),
                depth_doubt={"index"})
        r = s.solve(far, depth_doubt={"index"})
        assert ("index" in r.ray_tips) == taken, margin


def test_the_pipeline_gives_the_solver_the_right_camera(render_seq):
    from handmimic.eval import ik_replay
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    d = render_seq("OH", 0)
    rig = Sequence.open(d).rig
    pipe = Pipeline(rig, PipelineConfig())
    pipe._make_solver(_setup()[2])
    assert pipe.solver.right_centre == pytest.approx(tuple(rig.camera_center("right")))
    assert ik_replay  # (the replay sets it the same way: ik_replay.replay)


def _solve_with(cal, model, pose, pts, **kw):
    s = HandSolver(cal, IKConfig(**{"fold_point_rays": True, "fold_point_rays_behind_mm": None, **kw}))
    s.right_centre = RIGHT
    s.solve(model.points(zero_joints(), pose))
    s.solve(model.points(constrain({**zero_joints(), "index_mcp_fe": 60.0, "index_pip_fe": 70.0}), pose),
            depth_doubt={"index"})
    return s.solve(pts, depth_doubt={"index"})


def test_open_gate_acts_only_where_eq7_would_open_the_folded_finger():
    model, pose, cal = _setup()
    # (this hand and pose: eq. 7 on a point 15 mm in front along the left ray gives MCP + PIP ~151 deg,
    # 30 mm in front ~135 deg; the gate at 140 deg tells them apart)
    pts, tip = _folded(model, pose, 15.0)
    plain = _solve_with(cal, model, pose, pts, fold_point_rays_open_deg=None)
    gated = _solve_with(cal, model, pose, pts, fold_point_rays_open_deg=140.0)
    assert plain.ray_tips["index"][0] == "both"
    assert "index" not in gated.ray_tips  # eq. 7 as before
    assert gated.joints["index_mcp_fe"] + gated.joints["index_pip_fe"] > 140.0
    far, _ = _folded(model, pose, 30.0)
    off = _run(cal, model, pose, far, False)
    assert off.joints["index_mcp_fe"] + off.joints["index_pip_fe"] < 140.0
    r = _solve_with(cal, model, pose, far, fold_point_rays_open_deg=140.0)
    assert r.ray_tips["index"][0] == "both"
    e0 = np.linalg.norm(model.points(off.joints, pose)["index"] - tip)
    e = np.linalg.norm(model.points(r.joints, pose)["index"] - tip)
    assert e < 0.5 * e0
