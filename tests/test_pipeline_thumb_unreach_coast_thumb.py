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


def test_key_checked_and_on_by_default():
    assert TrackerConfig().thumb_unreach_coast == 3  # on since session 22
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


def test_coasting_thumb_refound_as_the_true_cap(t34, thumb_moves_run):
    off, _, moves_off = thumb_moves_run(t34, {"thumb_unreach_coast": 0}, thumb_unreach)
    on, _, moves_on = thumb_moves_run(t34, {"thumb_unreach_coast": 3}, thumb_unreach)
    assert off > 15.0 and moves_off == []  # the held pair is reachable: the plain trigger never fires
    assert on < 10.0
    assert len(moves_on) >= 1
    fr, views, el, er = moves_on[0]
    assert "right" in views and el < 4.0 and er < 4.0  # the coasting view's cap found again, both views on it


def test_follow_options_are_fresh_follow_candidates_off_the_caps():
    hand = SimpleNamespace(radius=10.0)
    cap = (np.array([100.0, 100.0]), 0.5)
    cands = [SimpleNamespace(uv=np.array([102.0, 100.0]), score=0.6, rim=True),  # 0.2 radii from the cap
             SimpleNamespace(uv=np.array([140.0, 100.0]), score=0.5, rim=True),
             SimpleNamespace(uv=np.array([100.0, 150.0]), score=0.5, rim=False)]  # a plain (template) one
    tr = SimpleNamespace(hand=hand, _thumb={"hand": hand, "hyps": [_hyp(None)], "cands": cands})
    out = thumb_unreach.follow_options(tr, [cap])
    assert [tuple(u) for u, _ in out] == [(140.0, 100.0), (100.0, 150.0)]
    assert out[0][1] == pytest.approx(0.5) and out[1][1] == pytest.approx(0.5 * 0.6)  # thumb._PLAIN_W
    tr._thumb["hyps"] = []  # follow not tracking: its candidates are another frame's
    assert thumb_unreach.follow_options(tr, [cap]) == []
    assert TrackerConfig().thumb_unreach_follow is False


@pytest.fixture(scope="module")
def tm6(render_seq):
    return render_seq("TM", 6)


def test_follow_candidate_paired_with_the_other_views_cap(tm6, thumb_moves_run):
    """TM seed 6: the right view's winner leaves the cap at frame 41 (25 px off, on the thumb's own body),
    the held pair is unreachable, but the left view's true cap is no cap facing across: only with
    ``thumb_unreach_follow`` is the pair (the right's cap, the left's follow candidate) re-found, on the
    true tip in both views, and the last frame's thumb passes. Both runs pin
    ``thumb_refind_stereo_unreach_mm`` off (session 23's default guard keeps TM s6's left view on its cap
    at frame 45, so the sequence passes without the follow)."""
    base = {"thumb_unreach_coast": 3, "thumb_refind_stereo_unreach_mm": 0.0}
    off, _, _ = thumb_moves_run(tm6, base, thumb_unreach)
    on, _, moves = thumb_moves_run(tm6, {**base, "thumb_unreach_follow": True}, thumb_unreach)
    assert off > 20.0
    assert on < 15.0
    fr, views, el, er = moves[0]
    assert el < 3.0 and er < 4.0
