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
    assert IKConfig().fold_epi_pair_px == 8.0  # on by default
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


def test_the_pipeline_names_only_pairs_refused_for_the_line():
    from handmimic.pipeline import fold_epi_pairs
    from handmimic.vision.stereo import StereoPoint

    two = {"left": (10.0, 20.0), "right": (30.0, 21.0)}
    uv = {"index": two, "middle": two, "ring": two, "thumb": two}
    m = {"index": StereoPoint((30.0, 21.0), None, False, 5.2, 0.0, reason="epipolar"),
         "middle": StereoPoint((30.0, 21.0), None, False, 9.0, 0.0, reason="epipolar"),  # beyond the limit
         "ring": StereoPoint((30.0, 21.0), None, False, 1.0, 0.0, reason="disparity"),  # another check
         "thumb": StereoPoint((30.0, 21.0), None, False, 2.0, 0.0, reason="epipolar")}
    assert fold_epi_pairs({"index", "middle", "ring"}, {}, uv, m, 8.0) == {"index"}
    assert fold_epi_pairs({"index", "middle"}, {}, uv, m, 10.0) == {"index", "middle"}
    assert fold_epi_pairs({"index"}, {"index": (0.0, 0.0, 500.0)}, uv, m, 8.0) == frozenset()  # a stereo tip
    assert fold_epi_pairs({"index"}, {}, {"index": {"left": (10.0, 20.0)}}, m, 8.0) == frozenset()  # one view
    assert fold_epi_pairs(set(), {}, uv, m, 8.0) == frozenset()


@pytest.fixture(scope="module")
def timr15(render_seq):
    return render_seq("TIMR", 15)


def _last_middle_mm(path, limit):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    # the fold prior's earlier cost (fold_prior_pip_gain 1.0), on which this case was measured: with the
    # PIP term doubled (the default since the same session) the one-ray solve is 14.8 mm, under the limit
    recs, _ = run_sequence_dir(path, {"ik": {"fold_epi_pair_px": limit, "fold_prior_pip_gain": 1.0}})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    p = last["points"]["middle"]
    return float(np.linalg.norm(np.asarray(p["xyz"]) - truth[last["frame"]]["points"]["middle"]["xyz"])), p


def test_timr15_middle_goes_on_both_rays(timr15):
    # the rendered TIMR seed 15 (the benchmark's sequence): both trackers fold the middle, the left point
    # 0.8 px and the right 5.7 px off its tip, the right 5.2 px off the left one's epipolar line
    off, p0 = _last_middle_mm(timr15, None)
    on, p1 = _last_middle_mm(timr15, 8.0)
    assert p0["source"] == "ray" and p0["ray_view"] in ("left", "right")
    assert p1["source"] == "ray" and p1["ray_view"] == "both"
    assert off > 15.0  # (17.4 mm: on the right ray)
    assert on < 0.75 * off, (off, on)
