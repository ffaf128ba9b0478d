"""A fold's stillness by the median of its last ends (vision/fold_still.py, ``TrackerConfig.fold_still_n``).

The module's logic on a stand-in tracker (the right view's middle ends of pool_off2 IMR s6, frames 36-43,
relative to its tracked knuckle point, where the old in-a-row test never counted past 2), and the rendered
off-default IMR s6 (noise 8, vary-look, lens distortion, principal offset: pool_off2's render): without the
key the right view never confirms the folded middle and it ends ~50 mm off; with it the middle is folded."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import fold_still
from handmimic.vision.config import TrackerConfig

# IMR s6 (pool_off2), right view, middle: the fold search's end relative to the tracked point, frames 36-43
# (its error against the truth 1.7 3.7 9.5 0.9 6.0 4.8 12.5 4.7 px; tip radius ~9 px)
IMR6 = [(5.0, 15.1), (3.4, 17.0), (6.2, 5.6), (5.7, 15.8), (0.6, 14.2), (1.6, 17.8), (-1.4, 6.2), (3.2, 11.4)]


class _Tr:
    def __init__(self, n=8, k=5, med_r=0.5):
        self.cfg = TrackerConfig(fold_still_n=n, fold_still_k=k, fold_still_med_r=med_r)
        self.frame = 0


def _feed(tr, rels, r=9.0, frame0=36, name="middle"):
    out = []
    for k, rel in enumerate(rels):
        tr.frame = frame0 + k
        rel = None if rel is None else np.asarray(rel, float)
        fold_still.note(tr, name, rel)
        out.append(rel is not None and fold_still.confirm(tr, name, rel, r))
    return out


def _old_chain(rels, r=9.0, still_r=0.5, confirm=3):
    """The in-a-row test of ``_fold_candidate`` (for comparison)."""
    seen, out = None, []
    for rel in rels:
        if rel is None:
            seen = None
            out.append(False)
            continue
        rel = np.asarray(rel, float)
        seen = (rel, seen[1] + 1) if seen is not None and np.hypot(*(rel - seen[0])) < still_r * r else (rel, 1)
        out.append(seen[1] >= confirm)
    return out


def test_median_confirms_where_the_chain_never_does():
    assert not any(_old_chain(IMR6))
    got = _feed(_Tr(), IMR6)  # 5 of the last 8 within 4.5 px of their median
    assert got == [False] * 5 + [True, False, True]
    # (frame 41 follows 40 within the chain's step, so the tracker asks only at 43, where the chain restarted)
    assert not got[2] and not got[6]  # an outlier end itself (frames 38, 42) is never taken
    got3 = _feed(_Tr(n=5, k=3), IMR6)
    assert got3[3] and not any(got3[:3])


def test_a_moving_end_is_not_at_rest():
    # an end still curling down the finger, 5 px a frame (0.56 radii), with every other frame an outlier
    rels = [(0.0, 5.0 * k) if k % 2 == 0 else (12.0, 5.0 * k) for k in range(8)]
    assert not any(_old_chain(rels))
    assert not any(_feed(_Tr(), rels))
    # 4 px a frame: both tests (3 of 5) take three ends in a row (spread under two tolerances) on the same frame
    rels = [(0.0, 4.0 * k) for k in range(3)]
    assert _old_chain(rels) == _feed(_Tr(n=5, k=3), rels) == [False, False, True]


def test_window_misses_and_clear():
    tr = _Tr()
    # ends at rest with a miss among them: the miss no longer restarts the count; a far end is no rest
    rels = [(4.0, 12.0), None, (4.2, 11.8), None, (4.0, 12.2), None, (3.8, 12.1), (4.1, 12.0), (9.0, 30.0)]
    assert not any(_old_chain(rels))
    assert _feed(tr, rels) == [False] * 7 + [True, False]
    # ends older than fold_still_n frames drop out
    tr2 = _Tr(n=5, k=3)
    assert _feed(tr2, [(4.0, 12.0), None, None, None, (4.2, 12.1), (4.1, 11.9)]) == [False] * 6
    fold_still.clear(tr, "middle")
    tr.frame += 1
    fold_still.note(tr, "middle", np.array([4.0, 12.0]))
    assert not fold_still.confirm(tr, "middle", np.array([4.0, 12.0]), 9.0)


def test_config_checked():
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_still_n=2)
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_still_n=8, fold_still_k=9)
    assert TrackerConfig().fold_still_n == 0  # off by default


@pytest.fixture(scope="module")
def imr_off(render_seq):
    return render_seq("IMR", 6, size=(640, 480), noise=8.0, distortion=True, principal_offset=True, vary_look=True)


def _last_middle(path, n):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    recs, _ = run_sequence_dir(path, {"tracker": {"fold_still_n": n, "fold_still_k": 5, "fold_still_med_r": 0.4}})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    g = truth[last["frame"]]["points"]["middle"]
    return float(np.linalg.norm(np.asarray(last["points"]["middle"]["xyz"]) - g["xyz"]))


def test_fold_still_folds_the_right_middle_under_side_light(imr_off):
    mm0 = _last_middle(imr_off, 0)
    mm1 = _last_middle(imr_off, 8)
    assert mm0 > 30.0, mm0  # without: the right view's middle on its knuckle, unfolded
    assert mm1 < 15.0, mm1  # the verdict's tip criterion
