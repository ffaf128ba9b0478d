"""``TrackerConfig.thumb_unreach_coast`` (session 22, :mod:`handmimic.vision.thumb_unreach`): the
re-find also runs while a view's :func:`handmimic.vision.thumb.follow` winner has coasted for that many
frames. Ground truth: rendered T seed 34 (held-out), where the right view's thumb tracks lose the cap
crossing the palm (from frame 35 the winner coasts, 29-38 px off); without the key the last frame's
thumb is 15.2 mm off, with 3 the pair re-found at frame 35 is the true cap in both views (1.7 / 1.3 px)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import thumb_unreach
from handmimic.vision.config import TrackerConfig


def test_key_checked_and_off_by_default():
    assert TrackerConfig().thumb_unreach_coast == 0
    assert TrackerConfig.from_dict({"thumb_unreach_coast": 3}).thumb_unreach_coast == 3
    for bad in (-1, 2.5):
        with pytest.raises(HandmimicError, match="thumb_unreach_coast"):
            TrackerConfig(thumb_unreach_coast=bad)


def _hyp(cand):
    return SimpleNamespace(pos=np.zeros(2), vel=np.zeros(2), cost=0.0, cand=cand)


def test_coasting_reads_follows_winner():
    hand = object()
    tr = SimpleNamespace(hand=hand, _thumb={"hand": hand, "hyps": [_hyp(None), _hyp(object())]})
    assert thumb_unreach.coasting(tr)  # the winner (first track) took no cap
    tr._thumb["hyps"].reverse()
    assert not thumb_unreach.coasting(tr)  # the winner measured a cap
    tr._thumb["hyps"] = []
    assert not thumb_unreach.coasting(tr)  # follow holds no tracks
    tr._thumb = {"hand": object(), "hyps": [_hyp(None)]}
    assert not thumb_unreach.coasting(tr)  # tracks of another hand
    assert not thumb_unreach.coasting(SimpleNamespace(hand=hand))  # follow never ran


@pytest.fixture(scope="module")
def t34(render_seq):
    return render_seq("T", 34)


def _run(path, tracker: dict):
    """A pipeline run: (the last frame's thumb 3-D error mm, [(frame, moved views, left px, right px)] of
    thumb_unreach's moves)."""
    import cv2

    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    cv2.setNumThreads(1)
    seq = Sequence.open(path)
    truth = {t["frame"]: t["points"]["thumb"] for t in seq.truth}
    pipe = Pipeline(seq.rig, PipelineConfig.from_dict({"tracker": tracker}))
    moves = []
    orig = thumb_unreach.apply

    def apply(lt, rt, lres, rres, *a, **k):
        m = orig(lt, rt, lres, rres, *a, **k)
        if m:
            t = truth[lt.frame]
            moves.append((lt.frame, m) + tuple(float(np.hypot(*np.subtract(res.points["thumb"], t[v])))
                                               for v, res in (("left", lres), ("right", rres))))
        return m

    thumb_unreach.apply = apply
    try:
        rec = None
        for fr in seq.frames():
            rec = pipe.process(fr).record
    finally:
        thumb_unreach.apply = orig
    p, t = rec["points"]["thumb"], seq.truth[-1]["points"]["thumb"]
    err = float("inf") if p["xyz"] is None else float(np.linalg.norm(np.subtract(p["xyz"], t["xyz"])))
    return err, moves


def test_coasting_thumb_refound_as_the_true_cap(t34):
    off, moves_off = _run(t34, {"thumb_unreach_coast": 0})
    on, moves_on = _run(t34, {"thumb_unreach_coast": 3})
    assert off > 15.0 and moves_off == []  # the held pair is reachable: the plain trigger never fires
    assert on < 10.0
    assert len(moves_on) >= 1
    fr, views, el, er = moves_on[0]
    assert "right" in views and el < 4.0 and er < 4.0  # the coasting view's cap found again, both views on it
