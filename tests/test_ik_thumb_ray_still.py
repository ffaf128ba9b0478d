"""IKConfig.thumb_ray_still (the thumb's one-ray solve pulled toward the previous posture, not the
constant-velocity prediction, hand/ik.py ``HandSolver._solve_rays``) and IKConfig.thumb_ray_switch_still
(the thumb's velocity 0 on a frame whose tip source changed)."""

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import LIMITS, HandModel, HandParams, HandPose, constrain

RIG = Rig.ideal(640, 480, baseline_mm=100.0)


def _ray(p_cam, view):
    uv = RIG.project(np.asarray(p_cam)[None], view)
    x, y = RIG.normalized_points(uv, view)[0]
    R, _ = RIG.pose(view)
    return RIG.camera_center(view), R.T @ np.array([x, y, 1.0])


def _thumb(frac):
    return constrain({**{n: 0.0 for n in LIMITS}, "thumb_tm_fe": 50.0 * frac, "thumb_mcp_fe": 40.0 * frac,
                      "thumb_ip_fe": 35.0 * frac})


def _run(still, view, key="thumb_ray_still"):
    """The thumb closes with a 3-D tip for 8 frames and then holds still with its stereo point lost: for 5
    frames only the other view's ray, through a wrong 2-D point (20 mm beside the tip), then only
    ``view``'s ray through the right one (TM seed 17: the right view re-found, the depth along its ray
    28.7 mm off). Returns the last frame's ray-solved tip error (mm)."""
    params = HandParams().scaled(0.95)
    pose = HandPose.facing_camera(450.0, roll_deg=5.0, offset=(50.0, 60.0))
    solver = HandSolver(HandCalibration(params, pose.R, pose.t), IKConfig(**{key: still}))
    model = HandModel(params)
    other = "right" if view == "left" else "left"
    for k in range(25):
        pts = model.points(_thumb(min(k, 8) / 10.0), pose)
        xyz, rays = dict(pts), None
        if 8 <= k < 13:
            xyz["thumb"] = None
            rays = {"thumb": {other: _ray(pts["thumb"] + np.array([0.0, 20.0, 0.0]), other)}}
        elif k >= 13:
            xyz["thumb"] = None
            rays = {"thumb": {view: _ray(pts["thumb"], view)}}
        r = solver.solve(xyz, rays=rays)
    assert r.ray_tips["thumb"][0] == view
    return float(np.linalg.norm(r.ray_tips["thumb"][1] - pts["thumb"]))


@pytest.mark.parametrize("key", ["thumb_ray_still", "thumb_ray_switch_still"])
@pytest.mark.parametrize("view", ["left", "right"])
def test_a_stopped_thumb_on_one_ray_stays_where_it_stopped(view, key):
    # the jump of the switch of views feeds the constant-velocity prediction, which carries the depth
    # along the good ray past the tip, and no measurement brings it back; either key keeps it
    assert _run(True, view, key) < 2.0
    assert _run(False, view, key) > 5.0
