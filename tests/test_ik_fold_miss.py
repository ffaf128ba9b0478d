"""IKConfig.fold_stereo_miss_mm: the fold prior's weight grows with how far the two views' rays miss
each other (a right point off the epipolar line: the 2-D points, and so the disparity, are that far off)."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import zero_joints
from test_ik_fold_relax import _scene as _fold_scene
from test_ik_fold_stereo import _err


def _scene(mcp, pip, off):
    """The folded index's true tip, both rays (the right one through the tip moved by ``off`` (3,) mm:
    x along the baseline is a disparity error, y across it takes the ray off the left one) and the
    midpoint of the rays as its stereo tip."""
    return _fold_scene(mcp, pip, off, left_off=False)


def _solve(cal, model, pose, xyz, rays, **kw):
    # the search's own weights (fold_relax_w's refinement after it off: tests/test_ik_fold_relax.py)
    kw.setdefault("fold_relax_w", None)
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, **{"fold_prior_pip_gain": 1.0, "fold_prior_index_pip_gain": None, "fold_prior_index_mcp_gain": 1.0, **kw}))  # the earlier cost
    s.solve(model.points(zero_joints(), pose))
    return s.solve(xyz, rays=rays, depth_doubt={"index"})


def test_the_key_is_checked():
    assert IKConfig().fold_stereo_miss_mm is None or IKConfig().fold_stereo_miss_mm > 0
    assert IKConfig.from_dict({"fold_stereo_miss_mm": None}).fold_stereo_miss_mm is None
    assert IKConfig.from_dict({"fold_stereo_miss_mm": 1.5}).fold_stereo_miss_mm == 1.5
    for bad in (0.0, -2.0):
        with pytest.raises(HandmimicError, match="fold_stereo_miss_mm"):
            IKConfig(fold_stereo_miss_mm=bad)


@pytest.mark.parametrize("off", [(-3.0, 3.0, 0.0), (3.0, 3.0, 0.0), (3.0, -3.0, 0.0)])
def test_rays_that_miss_lean_on_the_folded_posture(off):
    # the right point ~4 px off both along and across the epipolar line (3 mm at 480 mm): the fixed
    # weight leaves more of the depth to the wrong disparity (4.7-8.4 deg off) than the weight grown by
    # the rays' miss (0.2-3.4 deg)
    mcp, pip = 75.0, 95.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, off)
    fixed = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=None)
    miss = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5)
    assert _err(fixed, mcp, pip) > 4.5
    assert _err(miss, mcp, pip) < 0.75 * _err(fixed, mcp, pip)
    assert np.linalg.norm(miss.ray_tips["index"][1] - tip) < np.linalg.norm(fixed.ray_tips["index"][1] - tip)


def test_rays_that_meet_are_solved_as_with_the_fixed_weight():
    # a pure disparity error (the rays meet): the factor is 1, the same solve
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (1.6, 0.0, 0.0))
    fixed = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=None)
    miss = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5)
    for n in ("index_mcp_fe", "index_pip_fe", "index_mcp_aa"):
        assert miss.joints[n] == pytest.approx(fixed.joints[n], abs=1e-6)
    assert HandSolver(cal, IKConfig(fold_stereo_miss_mm=1.5))._fold_miss_weight(
        {"left": ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), "right": ((50.0, 0.0, 0.0), (0.0, 0.6, 0.8))}) == \
        pytest.approx(1.0 + (50.0 / 1.5) ** 2)  # skew rays 50 mm apart at their closest
