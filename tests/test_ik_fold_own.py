"""IKConfig.fold_stereo_own: the fold prior's centre moves toward the finger's own stereo posture
when the two views' rays meet (a finger that ends less folded than the fixed 0.85 of the limits)."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import IKConfig
from test_ik_fold_miss import _scene, _solve
from test_ik_fold_stereo import _err


def test_the_key_is_checked():
    assert IKConfig.from_dict({"fold_stereo_own": None}).fold_stereo_own is None
    assert IKConfig.from_dict({"fold_stereo_own": 0.5}).fold_stereo_own == 0.5
    for bad in (0.0, -1.0, 1.5):
        with pytest.raises(HandmimicError, match="fold_stereo_own"):
            IKConfig(fold_stereo_own=bad)


@pytest.mark.parametrize("mcp,pip", [(65.0, 80.0), (70.0, 82.0)])
def test_a_less_folded_finger_keeps_its_own_fold_when_the_rays_meet(mcp, pip):
    # exact 2-D points (the rays meet at the true tip): the fixed centre (PIP ~93.5 deg) pulls the
    # joints toward itself; the own centre leaves the stereo posture
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (0.0, 0.0, 0.0))
    # (65/80: 8.9 deg off with the fixed centre, 4.6 with half the own posture's share, 0.15 with all)
    fixed = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=None)
    half = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=0.5)
    own = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=1.0)
    assert _err(fixed, mcp, pip) > 5.0
    assert _err(half, mcp, pip) < 0.7 * _err(fixed, mcp, pip)
    assert _err(own, mcp, pip) < 1.0
    assert np.linalg.norm(own.ray_tips["index"][1] - tip) < np.linalg.norm(fixed.ray_tips["index"][1] - tip)


def test_rays_far_apart_keep_the_fixed_centre():
    # a right point far off the epipolar line: the own posture's share a ~ 0, the same solve
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (3.0, 40.0, 0.0))
    fixed = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=None)
    own = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=1.0)
    for n in ("index_mcp_fe", "index_pip_fe"):
        assert own.joints[n] == pytest.approx(fixed.joints[n], abs=0.05)


def test_a_disparity_error_on_meeting_rays_is_the_trade():
    # the cost of the own centre: rays that meet on a point 1.6 mm (~2 px) off along the baseline carry
    # a depth error the miss does not show, and the own posture follows it (75/95: 2.5 deg off with the
    # fixed centre, 15 with the own posture's full share)
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (1.6, 0.0, 0.0))
    fixed = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=None)
    own = _solve(cal, model, pose, xyz, rays, fold_stereo_miss_mm=1.5, fold_stereo_own=1.0)
    assert _err(own, 75.0, 95.0) > _err(fixed, 75.0, 95.0) + 5.0
