"""The fold ends of a view's long fingers assigned jointly (vision/fold_rank.py, ``TrackerConfig.fold_rank_r``).

The assignment's logic on a stand-in tracker: a folding finger's best end on a folded neighbour's point
goes to its own next end; two folding fingers whose best end is the same cap: the finger on whose column
it lies keeps it, the other takes its own next end (session 16's fold_taken refused only FOLDED holders,
and the next end the refused search took was often a neighbour still folding); where nothing clashes,
nothing changes."""

from __future__ import annotations

import numpy as np

from handmimic.vision import fold_rank
from handmimic.vision.config import TrackerConfig


class _C:
    def __init__(self, uv):
        self.uv = np.asarray(uv, float)


class _Hand:
    radius = 10.0
    palm_centre = np.array([140.0, 300.0])
    # open tips 150 px above the palm centre, 25 px apart; the axes straight up the image
    tips = {"index": np.array([100.0, 150.0]), "middle": np.array([125.0, 140.0]),
            "ring": np.array([150.0, 150.0]), "little": np.array([175.0, 165.0])}
    directions = {k: np.array([0.0, -1.0]) for k in tips}


class _Tr:
    def __init__(self, lost=(), folded=("ring",), **kw):
        self.cfg = TrackerConfig(fold_rank_r=1.5, **kw)
        self.hand = _Hand()
        self._turn_est = 0.0
        self.finger_lost = {k: k in lost for k in _Hand.tips}
        self.folded = {k: k in folded for k in _Hand.tips}


PALM = np.array([140.0, 300.0])
PREDS = {"index": np.array([100.0, 200.0]), "middle": np.array([125.0, 190.0]),
         "ring": np.array([150.0, 212.0]), "little": np.array([175.0, 205.0])}


def _list(*ends):
    """[(Candidate, dist)] best first: ends given as (uv, dist)."""
    return [(_C(uv), d) for uv, d in ends]


def test_an_end_on_a_kept_neighbour_point_goes_to_the_fingers_own_next_end():
    tr = _Tr()
    # the middle (first find) ranks the ring's folded cap (x 146, 6 px from the ring's point) lowest;
    # its own cap (x 126) second
    lists = {"middle": _list(((146.0, 216.0), -20.0), ((126.0, 212.0), -14.0))}
    out = fold_rank.assign(tr, lists, PREDS, PALM)
    assert set(out) == {"middle"} and np.allclose(out["middle"], (126.0, 212.0)), out


def test_two_searches_on_one_cap_the_column_decides():
    tr = _Tr()
    # the ring is still folding (it searches too); both rank the cap at x 148 best; the middle's next is
    # its own (x 127), the ring's next is 1.2 radii higher on its column
    preds = dict(PREDS, ring=np.array([150.0, 190.0]))
    lists = {"middle": _list(((148.0, 216.0), -22.0), ((127.0, 214.0), -16.0)),
             "ring": _list(((148.0, 216.0), -22.0), ((150.0, 204.0), -10.0))}
    out = fold_rank.assign(tr, lists, preds, PALM)
    assert set(out) == {"middle"} and np.allclose(out["middle"], (127.0, 214.0)), out  # the ring keeps its cap


def test_nothing_clashes_nothing_changes():
    tr = _Tr()
    lists = {"middle": _list(((126.0, 214.0), -20.0), ((146.0, 216.0), -25.0)),
             "index": _list(((101.0, 215.0), -18.0))}
    assert fold_rank.assign(tr, lists, PREDS, PALM) == {}
    # a kept point on the searcher's own column is the intruder's: the end stays
    preds = dict(PREDS, ring=np.array([128.0, 212.0]))  # the ring's point drifted onto the middle's column
    lists = {"middle": _list(((126.0, 216.0), -20.0), ((125.0, 195.0), -5.0))}
    assert fold_rank.assign(_Tr(fold_rank_exempt=True), lists, preds, PALM) == {}
    tr = _Tr()
    assert fold_rank.assign(tr, lists, preds, PALM) == {} and tr._rank_hot  # without: a clash, the end kept all the same


def test_where_every_end_is_taken():
    # the middle's (first find) only end is the ring's cap: by default it takes it all the same (a first find
    # refused keeps the finger from folding at all: a later hook, fold_column, separates two folded neighbours)
    lists = {"middle": _list(((147.0, 214.0), -20.0))}
    assert fold_rank.assign(_Tr(), lists, PREDS, PALM) == {}
    # with fold_rank_none it may take none this frame
    assert fold_rank.assign(_Tr(fold_rank_none=1.5), lists, PREDS, PALM) == {"middle": None}
    # a lost ring holds nothing: the middle takes the end
    assert fold_rank.assign(_Tr(lost=("ring",), fold_rank_none=1.5), lists, PREDS, PALM) == {}


def test_a_folded_finger_stays_rather_than_push_a_neighbour_off_its_own_end():
    # the folded index's settle end (x 121) lies on the middle's column, 5 px from the middle's best end (its own
    # cap); the middle's next end is 25 px higher: the index stays where it is
    preds = dict(PREDS, index=np.array([102.0, 200.0]))
    lists = {"index": _list(((121.0, 214.0), 0.5)), "middle": _list(((125.0, 217.0), -5.0), ((125.0, 192.0), 20.0))}
    tr = _Tr(folded=("index", "ring"), fold_rank_regret=1.5, fold_rank_stay=2.0)
    assert fold_rank.assign(tr, lists, preds, PALM) == {"index": None}


def test_choose_applies_the_assignment():
    tr = _Tr()
    a, b = _C((146.0, 216.0)), _C((126.0, 212.0))
    tr._rank_force = {"middle": np.array([126.0, 212.0]), "ring": None}
    assert fold_rank.choose(tr, "middle", [(a, -20.0), (b, -14.0)], a) is b
    assert fold_rank.choose(tr, "ring", [(a, -20.0)], a) is None
    assert fold_rank.choose(tr, "index", [(a, -20.0)], a) is a
    assert TrackerConfig().fold_rank_r == 0.0


def _last_ring_left(path, **kw):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    recs, _ = run_sequence_dir(path, {"tracker": kw})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    g = truth[last["frame"]]["points"]["ring"]["left"]
    return float(np.hypot(*(np.asarray(last["points"]["ring"]["left"]) - g)))


def test_the_ring_keeps_its_own_cap_timr48(render_seq):
    """TIMR seed 48 (rendered, 640x480, noise-free): near the end the left ring's search takes the folded
    middle's cap (21.8 px off at the last frame); with the joint assignment the ring's end clashes with the
    middle's, the middle's column wins and the ring keeps its own tip."""
    path = render_seq("TIMR", 48)
    off = _last_ring_left(path)
    on = _last_ring_left(path, fold_rank_r=1.5)  # (the measured setting: the other keys' defaults)
    assert off > 15.0, off
    assert on < 6.0, on
