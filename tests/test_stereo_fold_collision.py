"""Two one-view folds on the same folded tip (stereo.fold_collision): the right tracker's spurious fold
of an open finger, sitting on another finger's folded tip, must not give that open finger a 3-D point
far off its truth (TM seed 0's last frame: the ring 105 mm off)."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.stereo import StereoConfig, StereoMatcher


def _result(points):
    win = {n: (int(p[0]) - 30, int(p[1]) - 30, int(p[0]) + 30, int(p[1]) + 30) for n, p in points.items()}
    return SimpleNamespace(state="tracking", points=dict(points), windows=win, radius=9.0)


def _run(folded_pair, **cfg):
    rig, left, right, pts, ul, ur = folded_pair
    pr = {n: tuple(p) for n, p in ur.items()}
    pr["index"] = (ur["index"][0], ur["index"][1] - 50.0)  # the right tracker stayed on the index knuckle
    pr["middle"] = tuple(ur["index"])  # ... and "folded" the open middle onto the index's folded tip
    rr = _result(pr)
    # the middle's spurious fold projects 140 px (15.6 radii) from the left tracker's middle; TM seed 0's
    # ring: 11.4 radii, inside fold_reach_r's 12. The reach is widened so that this pair reproduces it
    m = StereoMatcher(rig, StereoConfig(**{"fold_reach_r": 16.0, **cfg}))
    fold = {"left": {"index": True}, "right": {"middle": True}}
    return [m.match(left, right, ul, rr, folded=fold) for _ in range(5)], pts


def _err(sp, truth):
    return float(np.linalg.norm(np.asarray(sp.xyz, float) - truth))


def test_without_the_check_the_spurious_fold_is_a_gross_outlier(folded_pair):
    runs, pts = _run(folded_pair, fold_collision="off")
    last = runs[-1]
    assert last["middle"].reliable and _err(last["middle"], pts["middle"]) > 30.0
    assert _err(last["middle"], pts["index"]) < 10.0  # it is the index's folded tip


@pytest.mark.parametrize("rematch", [True, False])
def test_a_collision_leaves_no_reliable_point_far_from_its_truth(folded_pair, rematch):
    runs, pts = _run(folded_pair, fold_rematch=rematch)  # the default fold_collision: "drop"
    for res in runs:
        for n in ("thumb", "index", "middle", "ring"):
            if res[n].reliable:
                assert _err(res[n], pts[n]) < 10.0, n
    last = runs[-1]
    assert not last["index"].reliable and last["index"].reason == "collision"
    if rematch:  # the open middle is matched from the left tracker's point instead
        assert last["middle"].reliable and _err(last["middle"], pts["middle"]) < 5.0
    else:
        assert not last["middle"].reliable and last["middle"].reason == "collision"


def test_score_keeps_the_higher_scoring_fold_and_is_no_better_here(folded_pair):
    # (why "drop" is the default: the spurious fold outscores the true one on this pair)
    last = _run(folded_pair, fold_collision="score", fold_rematch=False)[0][-1]
    assert not last["index"].reliable and last["index"].reason == "collision"
    assert last["middle"].reliable and last["middle"].score > last["index"].score


def test_fold_collision_setting_is_checked():
    with pytest.raises(HandmimicError):
        StereoConfig(fold_collision="maybe")

