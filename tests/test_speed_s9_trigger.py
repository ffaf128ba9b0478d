"""thumb_refind's trigger decided first on a small crop (speed, session 9:
:func:`handmimic.vision.thumb_refind._cannot_fire`, ``TrackerConfig.thumb_refind_trigger_local``).
Ground truth: the full-window trigger (:func:`thumb_refind.trigger_caps` with the precheck off) on
every call the pipeline makes in rendered TM seed 12 (the thumb over the palm under the folding
middle: the trigger fires in some frames and not in others); the pipeline's records with and
without the precheck."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.vision import thumb_refind
from handmimic.vision.config import TrackerConfig


@pytest.fixture(scope="module")
def tm12(render_seq):
    return render_seq("TM", 12)


def _run(path, tracker=None):
    from handmimic.eval.movements import run_sequence_dir
    recs, _ = run_sequence_dir(path, {"tracker": tracker or {}})
    return recs


def test_trigger_local_key():
    assert TrackerConfig().thumb_refind_trigger_local
    assert not TrackerConfig.from_dict({"thumb_refind_trigger_local": False}).thumb_refind_trigger_local


def test_precheck_never_rules_out_a_trigger(tm12, monkeypatch):
    """Each call: the crop's verdict (exact test alone, and with the local peak picking) against the
    full window's; a "cannot fire" is always a full-window None, and the precheck rules out most of
    the calls that do not fire."""
    orig = thumb_refind.trigger_caps
    seen = []

    def spy(tr, image, win, p, side):
        monkeypatch.setattr(thumb_refind, "_PRECHECK", [False])
        full = orig(tr, image, win, p, side)
        monkeypatch.setattr(thumb_refind, "_PRECHECK", [True])
        seen.append((full is not None, thumb_refind._cannot_fire(tr, image, win, p, side, False),
                     thumb_refind._cannot_fire(tr, image, win, p, side, True)))
        return full

    monkeypatch.setattr(thumb_refind, "trigger_caps", spy)
    _run(tm12)
    assert len(seen) > 20
    fired = [s for s in seen if s[0]]
    quiet = [s for s in seen if not s[0]]
    assert fired and quiet  # the sequence holds both
    assert not any(exact or local for _, exact, local in fired)
    # every call the exact test rules out, the local test rules out too; and it finds most quiet calls
    assert all(local for _, exact, local in seen if exact)
    assert sum(local for _, _, local in quiet) >= 0.5 * len(quiet)  # (28 of 47 measured)


def test_pipeline_records_the_same(tm12, monkeypatch, same_records):
    """The pipeline with the precheck (the default) against the full-window trigger on every call."""
    new = _run(tm12)
    monkeypatch.setattr(thumb_refind, "_PRECHECK", [False])
    old = _run(tm12)
    same_records(new, old)


def test_no_candidates_never_drops_a_candidate(tm12, monkeypatch):
    """Each call the stereo re-find makes: when no_candidates says so, thumb_refind.candidates on the
    window's full cap list is empty; it says so in some calls (the thumb still, nothing arriving)."""
    from handmimic.vision import thumb
    from handmimic.vision.thumb_refind import _side
    orig = thumb_refind.no_candidates
    seen = []

    def spy(tr, image, win, p, others, hist):
        out = orig(tr, image, win, p, others, hist)
        _, side = _side(tr)
        caps = thumb.cap_tips(tr, image, win, k=20, min_score=0.3)
        seen.append((out, len(list(thumb_refind.candidates(tr, image, win, caps, p, side, others, hist)))))
        return out

    monkeypatch.setattr(thumb_refind, "no_candidates", spy)
    _run(tm12)
    assert any(n for _, n in seen)  # candidates exist in some calls
    assert any(skip for skip, _ in seen)
    assert not any(skip and n for skip, n in seen)


def test_no_candidates_far_from_the_held_point():
    """A synthetic case: no pixel of the window lies in the candidates' distance band (every pixel
    within a tip radius of the held point, or of another finger's point): nothing can be a candidate."""
    from types import SimpleNamespace
    hand = SimpleNamespace(radius=10.0, polarity=1, contrast=100.0)
    tr = SimpleNamespace(cfg=TrackerConfig(), hand=hand, bg=None)
    img = np.zeros((100, 100), np.uint8)
    p = np.array([50.0, 50.0])
    # a 9 x 9 px window around p: every pixel within 1 tip radius - 1 px of p
    assert thumb_refind.no_candidates(tr, img, (46, 46, 55, 55), p, [], [img])
    # the window far out, every pixel within 1.5 radii - 1 px of another finger's point
    assert thumb_refind.no_candidates(tr, img, (76, 76, 84, 84), p, [np.array([80.0, 80.0])], [img])


def test_precheck_early_answer_is_the_full_loops():
    """(speed, session 11) _cannot_fire stops its peak loop at the first prefix of the peaks (best
    first) whose answer is "fires": random peak lists (distance, score descending, faces back) give
    that prefix's answer equal to the whole list's, whenever the prefix says it fires."""
    rng = np.random.default_rng(0)
    stopped = 0
    for _ in range(3000):
        n = int(rng.integers(1, 8))
        scores = np.sort(rng.choice([0.3, 0.5, 0.50005, 0.7, 0.9], n))[::-1]  # (ties and _EPS-near scores)
        own = [(float(rng.choice([2.0, 5.0, 5.0, 8.0])), float(s), bool(rng.random() < 0.4)) for s in scores]
        full = thumb_refind._quiet(own)
        for k in range(1, n + 1):
            if not thumb_refind._quiet(own[:k]):
                stopped += k < n
                assert not full, own
                break
    assert stopped > 100
    assert thumb_refind._quiet([]) and not thumb_refind._quiet([(1.0, 0.5, True)])
    assert thumb_refind._quiet([(1.0, 0.5, False), (2.0, 0.4, True)])
