"""IKConfig.fold_stereo_cap_mm (session 11, foldik): the other ray's distance in the two-ray fold solve
(HandSolver._solve_fold_stereo) counts up to the cap, so a pair whose one view is far off along the
epipolar line (the rays still meet, at a wrong depth) no longer drags the folded finger to that depth."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import zero_joints
from test_ik_fold_miss import _scene
from test_ik_fold_stereo import _err


def _solve(cal, model, pose, xyz, rays, **kw):
    s = HandSolver(cal, IKConfig(**kw))
    s.solve(model.points(zero_joints(), pose))
    return s.solve(xyz, rays=rays, depth_doubt={"index"})


def test_the_key_is_checked():
    assert IKConfig.from_dict({"fold_stereo_cap_mm": None}).fold_stereo_cap_mm is None
    assert IKConfig.from_dict({"fold_stereo_cap_mm": 6}).fold_stereo_cap_mm == 6.0
    for bad in (0.0, -3.0):
        with pytest.raises(HandmimicError, match="fold_stereo_cap_mm"):
            IKConfig(fold_stereo_cap_mm=bad)


@pytest.mark.parametrize("dx", [-14.0, 14.0])
def test_a_far_disparity_error_stops_pulling(dx):
    # the right point ~20 px off along the baseline (14 mm at the tip): the rays meet 40+ mm off in depth
    mcp, pip = 75.0, 95.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (dx, 0.0, 0.0))
    free = _solve(cal, model, pose, xyz, rays, fold_stereo_cap_mm=None)
    cap = _solve(cal, model, pose, xyz, rays, fold_stereo_cap_mm=6.0)
    assert free.ray_tips["index"][0] == cap.ray_tips["index"][0] == "both"
    e_free = np.linalg.norm(free.ray_tips["index"][1] - tip)
    e_cap = np.linalg.norm(cap.ray_tips["index"][1] - tip)
    assert e_cap < 0.6 * e_free
    assert _err(cap, mcp, pip) < _err(free, mcp, pip)


def test_a_small_disparity_error_is_solved_as_uncapped():
    # 1.6 mm along the baseline: every candidate near the answer is within the cap of the other ray
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (1.6, 0.0, 0.0))
    free = _solve(cal, model, pose, xyz, rays, fold_stereo_cap_mm=None)
    cap = _solve(cal, model, pose, xyz, rays, fold_stereo_cap_mm=6.0)
    for n in ("index_mcp_fe", "index_pip_fe", "index_mcp_aa"):
        assert cap.joints[n] == pytest.approx(free.joints[n], abs=1e-6)
