"""Searches not rerun on a still image (speed, session 10: ``handmimic.vision.still_skip``,
``TrackerConfig.still_skip_grey`` / ``still_reuse_grey``). Ground truth: on rendered TIMR seed 0 (the
hand still at the start and for the last 13 frames, a held fist) every skipped fold search, run for
real at that moment, finds nothing (and leaves no pending confirmation); every reused candidate list
equals the real search's; the tracked points equal those without the keys."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import still_skip, thumb
from handmimic.vision.config import TrackerConfig

ON = {"still_skip_grey": 8.0, "still_reuse_grey": 2.0}


@pytest.fixture(scope="module")
def timr0(render_seq):
    return render_seq("TIMR", 0)


def _run(path, tracker=None):
    from handmimic.eval.movements import run_sequence_dir
    recs, _ = run_sequence_dir(path, {"tracker": tracker or {}})
    return recs


def test_keys_off_by_default_and_validated():
    cfg = TrackerConfig()
    assert cfg.still_skip_grey == 0.0 and cfg.still_reuse_grey == 0.0
    assert TrackerConfig.from_dict(ON).still_skip_grey == 8.0
    for bad in ({"still_skip_grey": -1.0}, {"still_reuse_grey": -0.5}, {"still_skip_move_r": -0.1},
                {"still_skip_turn_deg": -1.0}):
        with pytest.raises(HandmimicError):
            TrackerConfig.from_dict(bad)


def _pts(recs):
    """Every record's 2-D points (px), 3-D points (mm) and human joints (deg), in one list (None where missing)."""
    out = []
    for r in recs:
        for k, p in sorted((r.get("points") or {}).items()):
            for part in ("left", "right", "xyz"):  # px, px, mm
                v = (p or {}).get(part)
                out.append(None if v is None else tuple(float(x) for x in v))
        for k, v in sorted((r.get("human") or {}).items()):
            out.append(None if v is None else (float(v),))
    return out


def test_skips_are_searches_that_find_nothing(timr0, monkeypatch):
    """Each skipped fold search, run for real on the same frame and state, finds nothing; each
    reused list of caps / window candidates is the real search's (same count, points within 1e-6
    px); and the keys do act on this sequence."""
    from handmimic.vision.tracker import FingertipTracker

    orig_search, orig_caps, orig_win = still_skip.search, still_skip.caps, still_skip.window_tips
    stats = {"skipped": 0, "caps": 0, "win": 0}

    def spy_search(tr, image, name, pred, palm, lost=False, settle=False):
        n0 = getattr(tr, "_still_skip_n", 0)
        seen = dict(tr._fold_seen)
        c = orig_search(tr, image, name, pred, palm, lost, settle)
        if getattr(tr, "_still_skip_n", 0) > n0:  # skipped: what the search would have given
            stats["skipped"] += 1
            real = FingertipTracker._fold_search(tr, image, name, pred, palm, lost, settle)
            assert real is None and tr._fold_seen.get(name) is None
            tr._fold_seen.clear()
            tr._fold_seen.update(seen)
        return c

    def same(a, b):
        assert len(a) == len(b)
        for p, q in zip(a, b):
            assert np.allclose(p.uv, q.uv, atol=1e-6) and np.allclose(p.direction, q.direction, atol=1e-6)

    def spy_caps(tr, image, win):
        n0 = getattr(tr, "_still_reuse_n", 0)
        got = orig_caps(tr, image, win)
        if getattr(tr, "_still_reuse_n", 0) > n0:
            stats["caps"] += 1
            same(got, thumb.cap_tips(tr, image, win))
        return got

    def spy_win(tr, image, crop, win, down, name):
        n0 = getattr(tr, "_still_reuse_n", 0)
        got = orig_win(tr, image, crop, win, down, name)
        if getattr(tr, "_still_reuse_n", 0) > n0:
            stats["win"] += 1
            same(got, tr._dark_tips(image, crop, win, down))
        return got

    monkeypatch.setattr(still_skip, "search", spy_search)
    monkeypatch.setattr(still_skip, "caps", spy_caps)
    monkeypatch.setattr(still_skip, "window_tips", spy_win)
    _run(timr0, ON)
    assert stats["skipped"] >= 5 and stats["caps"] > 3 and stats["win"] > 10, stats


def test_points_equal_with_and_without(timr0):
    a, b = _pts(_run(timr0)), _pts(_run(timr0, ON))
    assert len(a) == len(b) and len(a) > 100
    for p, q in zip(a, b):
        assert (p is None) == (q is None)
        if p is not None:
            assert np.allclose(p, q, atol=1e-3)


def test_a_changed_image_is_searched_again():
    """The reduction test: a cell changed by more than the threshold is not still."""
    e = {"box": (0, 0, 4, 4), "ref": np.full((4, 4), 100, np.uint8)}
    small = np.full((6, 6), 100, np.uint8)
    assert still_skip._unchanged(small, e, 2.0)
    small[2, 3] = 103
    assert not still_skip._unchanged(small, e, 2.0)
    assert still_skip._unchanged(small, e, 3.0)
    small[5, 5] = 200  # outside the box: not read
    assert still_skip._unchanged(small, e, 3.0)
