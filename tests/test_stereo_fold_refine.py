"""A fingertip folded in BOTH views (``StereoConfig.fold_refine``): the right tracker's folded tip, off
along the epipolar line (the trackers' folded tip lands on different parts of the shaded cap in the two
views), is replaced by the left patch's correlation match near it, even at a wide baseline where
``refine_mm_per_px`` keeps the refinement off for open tips."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.stereo import StereoConfig, StereoMatcher

NAMES = ("thumb", "index", "middle", "ring", "wrist")


def _result(points):
    win = {n: (int(p[0]) - 30, int(p[1]) - 30, int(p[0]) + 30, int(p[1]) + 30) for n, p in points.items()}
    return SimpleNamespace(state="tracking", points={n: tuple(p) for n, p in points.items()}, windows=win,
                           radius=9.0)


FOLD = {"left": {"index": True}, "right": {"index": True}}


@pytest.mark.parametrize("dx", [-2.5, 2.0])
def test_a_tip_folded_in_both_views_is_refined_along_the_line(folded_pair, dx):
    rig, left, right, pts, ul, ur = folded_pair
    off = (ur["index"][0] + dx, ur["index"][1])  # the right tracker's folded tip, dx px along the line
    rr = _result(dict(ur, index=off))
    errs = {}
    for on in (False, True):
        # (this noise-free folded tip's patch scores 0.699 at its right place, the palm's edges behind it
        # shift between the views: below the default fold_refine_score of 0.7)
        m = StereoMatcher(rig, StereoConfig(fold_refine=on, fold_refine_score=0.6))
        m.match(left, right, ul, rr, folded=FOLD)
        sp = m.match(left, right, ul, rr, folded=FOLD)["index"]
        assert sp.reliable and sp.reason == ""
        errs[on] = float(np.linalg.norm(sp.xyz - pts["index"]))
        if on:
            assert abs(sp.right[0] - ur["index"][0]) < 1.0 and sp.score >= 0.6
        else:
            assert sp.right == pytest.approx(off)  # the old behaviour: the tracker's point as it is
    assert errs[False] > 6.0 and errs[True] < 2.0, errs
    # below fold_refine_score: the tracker's point stays
    m = StereoMatcher(rig, StereoConfig(fold_refine_score=0.75))
    assert m.match(left, right, ul, rr, folded=FOLD)["index"].right == pytest.approx(off)


def test_an_open_tip_at_a_wide_baseline_is_not_refined(folded_pair):
    rig, left, right, pts, ul, ur = folded_pair
    off = (ur["index"][0] + 2.0, ur["index"][1])
    rr = _result(dict(ur, index=off))
    m = StereoMatcher(rig)  # fold_refine on by default, but no fold flag: refine_mm_per_px decides
    m.match(left, right, ul, rr)
    assert m.match(left, right, ul, rr)["index"].right == pytest.approx(off)
    # folded in one view only: the one-view path, not the refinement
    res = StereoMatcher(rig).match(left, right, ul, rr, folded={"left": {}, "right": {"index": True}})
    assert res["index"].right == pytest.approx(off)


def test_fold_refine_settings_are_checked():
    with pytest.raises(HandmimicError, match="fold_refine_score"):
        StereoConfig(fold_refine_score=1.5)
    with pytest.raises(HandmimicError, match="fold_mask_factor"):
        StereoConfig(fold_mask_factor=-1.0)


@pytest.mark.parametrize("extra", [{"fold_mask_factor": 0.9}, {"fold_fallback": True}])
def test_the_fold_options_still_find_the_folded_tip(folded_pair, extra):
    rig, left, right, pts, ul, ur = folded_pair
    off = (ur["index"][0] - 2.5, ur["index"][1])
    rr = _result(dict(ur, index=off))
    sp = StereoMatcher(rig, StereoConfig(fold_refine_score=0.6, **extra)).match(left, right, ul, rr, folded=FOLD)
    assert sp["index"].reliable and float(np.linalg.norm(sp["index"].xyz - pts["index"])) < 4.0  # (7.9 unrefined)
    # fold_fallback: a folded tracker point off the epipolar line is matched by the correlation (its
    # score 0.699 is below acquire_score: reliable once confirmed, on the third frame)
    bad = _result(dict(ur, index=(ur["index"][0], ur["index"][1] + 8.0)))
    m = StereoMatcher(rig, StereoConfig(fold_refine_score=0.6, **extra))
    for _ in range(3):
        res = m.match(left, right, ul, bad, folded=FOLD)
    if extra.get("fold_fallback"):
        assert res["index"].reliable and float(np.linalg.norm(res["index"].xyz - pts["index"])) < 4.0
    else:
        assert not res["index"].reliable and res["index"].reason == "epipolar"
