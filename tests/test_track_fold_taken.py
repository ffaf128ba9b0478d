"""A fold end on another folded finger's point is that finger's (vision/fold_taken.py, ``TrackerConfig.fold_taken_r``).

A rendered TIMR sequence (seed 2, 640x480, noise-free, the benchmark's render): in the fist the ring's
settle search jumps onto the middle's folded tip, lower on the palm, in both views (left frame 43, right
frame 47, 27-29 px; the middle's own point stays on its tip), and the ring ends 24-25 px off in both
views. With the rule the middle's point refuses that end and the ring stays on its own tip. Plus the
rule's logic on a stand-in tracker."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.vision import fold_taken
from handmimic.vision.config import TrackerConfig


@pytest.fixture(scope="module")
def timr2(render_seq):
    return render_seq("TIMR", 2)


def _last_ring(path, r, column=False):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    recs, _ = run_sequence_dir(path, {"tracker": {"fold_taken_r": r, "fold_taken_column": column}})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    out = {}
    for v in ("left", "right"):
        g = truth[last["frame"]]["points"]["ring"][v]
        out[v] = float(np.hypot(*(np.asarray(last["points"]["ring"][v]) - g)))
    return out


def test_fold_taken_keeps_the_ring_off_the_middles_tip(timr2):
    off = _last_ring(timr2, 0.0)
    on = _last_ring(timr2, 1.5)
    assert off["left"] > 18.0 and off["right"] > 18.0, off  # without: on the middle's folded tip
    assert on["left"] < 10.0 and on["right"] < 4.0, on
    on = _last_ring(timr2, 1.5, column=True)  # (the measured setting)
    assert on["left"] < 10.0 and on["right"] < 4.0, on


class _KF:
    def __init__(self, p):
        self.position = np.asarray(p, float)


class _Hand:
    palm_centre = np.array([140.0, 300.0])
    # open tips 150 px above the palm centre, 25 px apart; the axes straight up the image
    tips = {"index": np.array([100.0, 150.0]), "middle": np.array([125.0, 140.0]),
            "ring": np.array([150.0, 150.0]), "little": np.array([175.0, 165.0])}
    directions = {k: np.array([0.0, -1.0]) for k in tips}


class _Tr:
    def __init__(self, pts, folded, lost=(), column=False):
        self.cfg = TrackerConfig(fold_taken_r=1.5, fold_taken_column=column)
        self.hand = _Hand()
        self._turn_est = 0.0
        self.filters = {k: _KF(p) for k, p in pts.items()}
        self.folded = {k: k in folded for k in pts}
        self.finger_lost = {k: k in lost for k in pts}


def test_refused_only_near_another_folded_tracked_finger():
    r = 10.0
    pts = {"index": (100.0, 200.0), "middle": (125.0, 205.0), "ring": (150.0, 200.0), "little": (172.0, 190.0)}
    tr = _Tr(pts, folded=("middle", "little"))
    assert fold_taken.refused(tr, "ring", np.array([130.0, 210.0]), r)  # 0.7 radii from the folded middle
    assert not fold_taken.refused(tr, "ring", np.array([150.0, 212.0]), r)  # its own place: 2.6 r from the middle
    assert not fold_taken.refused(tr, "middle", np.array([126.0, 206.0]), r)  # its own point is no other's
    assert fold_taken.refused(tr, "ring", np.array([170.0, 195.0]), r)  # the little finger's (tracked) point
    assert not fold_taken.refused(tr, "middle", np.array([101.0, 201.0]), r)  # the index is not folded
    tr = _Tr(pts, folded=("middle",), lost=("middle",))
    assert not fold_taken.refused(tr, "ring", np.array([130.0, 210.0]), r)  # a lost finger holds nothing
    tr.cfg = TrackerConfig()
    assert TrackerConfig().fold_taken_r == 0.0


def test_column_option_keeps_an_end_on_its_own_column():
    r = 10.0
    palm = np.array([140.0, 300.0])
    # the folded middle's point has drifted onto the ring's column (x 145): the ring's end at x 149 is its own
    pts = {"index": (100.0, 200.0), "middle": (145.0, 205.0), "ring": (150.0, 180.0), "little": (175.0, 190.0)}
    c = np.array([149.0, 212.0])
    assert fold_taken.refused(_Tr(pts, folded=("middle",)), "ring", c, r, palm)  # plain rule: refused
    tr = _Tr(pts, folded=("middle",), column=True)
    assert not fold_taken.refused(tr, "ring", c, r, palm)  # x 149: 1 px from the ring's column, 24 from the middle's
    assert fold_taken.refused(tr, "ring", np.array([133.0, 212.0]), r, palm)  # x 133: nearer the middle's column
    assert fold_taken.refused(tr, "ring", c, r)  # without a palm centre: the plain rule
