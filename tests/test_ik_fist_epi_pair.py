"""IKConfig.fold_epi_pair_px (session 10, fist helper): a folded finger whose two views' points the
stereo matcher refused only for the epipolar check is solved on both rays (HandSolver.fold_pairs,
:meth:`HandSolver._solve_fold_stereo`), not on the one ray :meth:`HandSolver._solve_fold` picks."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import zero_joints
from test_ik_fold_miss import _scene
from test_ik_fold_stereo import _err


def _solve_pair(cal, model, pose, xyz, rays, pairs, **kw):
    s = HandSolver(cal, IKConfig(fold_stereo_mm_per_rad=10.0, fold_epi_pair_px=8.0, **kw))
    s.solve(model.points(zero_joints(), pose))
    s.fold_pairs = frozenset(pairs)
    xyz = {k: v for k, v in xyz.items() if k != "index"}  # the matcher refused the pair: no stereo tip
    return s.solve(xyz, rays=rays, depth_doubt={"index"})


def test_the_key_is_checked():
    assert IKConfig().fold_epi_pair_px is None or IKConfig().fold_epi_pair_px > 0
    assert IKConfig.from_dict({"fold_epi_pair_px": None}).fold_epi_pair_px is None
    assert IKConfig.from_dict({"fold_epi_pair_px": 8}).fold_epi_pair_px == 8.0
    for bad in (0.0, -3.0):
        with pytest.raises(HandmimicError, match="fold_epi_pair_px"):
            IKConfig(fold_epi_pair_px=bad)
    model, pose, cal, *_ = _scene(75.0, 95.0, (0.0, 0.0, 0.0))
    assert HandSolver(cal).fold_pairs == frozenset()  # nothing named: the one-ray fold solve


@pytest.mark.parametrize("off", [(0.0, 4.0, 0.0), (0.0, -4.0, 0.0), (2.0, 4.0, 0.0)])
def test_a_named_pair_goes_on_both_rays(off):
    # the right point off the left one's epipolar line (y across the baseline): without a name the
    # finger lies on one view's ray; named, the two-ray fold solve, its tip between the two rays
    mcp, pip = 75.0, 95.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, off)
    one = _solve_pair(cal, model, pose, xyz, rays, ())
    both = _solve_pair(cal, model, pose, xyz, rays, ("index",))
    assert one.ray_tips["index"][0] in ("left", "right")
    assert both.ray_tips["index"][0] == "both"
    assert np.linalg.norm(both.ray_tips["index"][1] - tip) < 6.0
    assert _err(both, mcp, pip) < 8.0


def test_a_name_without_two_rays_or_fold_changes_nothing():
    # one ray only: the named finger's solve is the one-ray fold solve, the same joints
    model, pose, cal, xyz, rays, tip = _scene(75.0, 95.0, (0.0, 4.0, 0.0))
    left = {"index": {"left": rays["index"]["left"]}}
    a = _solve_pair(cal, model, pose, xyz, left, ())
    b = _solve_pair(cal, model, pose, xyz, left, ("index",))
    assert a.ray_tips["index"][0] == b.ray_tips["index"][0] == "left"
    for n in ("index_mcp_fe", "index_pip_fe", "index_mcp_aa"):
        assert b.joints[n] == pytest.approx(a.joints[n], abs=1e-9)
