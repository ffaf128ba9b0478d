"""The weight of the folded posture in IKConfig.fold_stereo_mm_per_rad: a folded tip's 2-D points are
several px off (IR seed 12: the right view's folded index 4.7 px off, 19 mm in 3-D), so the two rays
set the depth less surely than 1 px would; a stronger pull keeps a near-fist finger's joints while a
wide baseline still keeps the stereo depth of a finger far from the fist."""

import numpy as np
import pytest

from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import limit_violations, zero_joints
from test_ik_fold_stereo import _err, _scene


def _solve(k, mcp, pip, off):
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, off)
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=k, fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0))  # the index's earlier cost
    s.solve(model.points(zero_joints(), pose))
    r = s.solve(xyz, rays=rays, depth_doubt={"index"})
    assert not limit_violations(r.joints)
    return r, tip


@pytest.mark.parametrize("off", [-4.0, -2.5, 2.5, 4.0])
def test_a_stronger_pull_bounds_a_larger_disparity_error_near_the_fist(off):
    # the right 2-D point 2.5-4 mm (~3-5 px) off along the baseline at a near-fist posture
    mcp, pip = 75.0, 95.0
    weak, _ = _solve(10.0, mcp, pip, off)
    strong, tip = _solve(20.0, mcp, pip, off)
    assert _err(strong, mcp, pip) < 4.5
    assert _err(strong, mcp, pip) < _err(weak, mcp, pip)
    assert np.linalg.norm(strong.ray_tips["index"][1] - tip) < 3.5


def test_exact_rays_near_the_fist_stay_near_the_truth_with_the_stronger_pull():
    r, tip = _solve(20.0, 75.0, 95.0, 0.0)
    assert _err(r, 75.0, 95.0) < 2.0
    assert np.linalg.norm(r.ray_tips["index"][1] - tip) < 1.5
