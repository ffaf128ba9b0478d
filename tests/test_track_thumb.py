"""The thumb folding across the palm (movement T): over the palm its tip cap is as bright as
the palm around it, marked only by the dark rim of its outline; ``thumb_rim`` (``refined``, the
default, dark background) looks for it there with half-ring templates on the rims' black-hat
(followed part of the way: other rims of the palm still lure it; ``thumb_follow``,
tests/test_track_thumb_follow.py, follows it to the tip)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Extractor
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def closing_thumb(render_seq):
    return render_seq("T", 0, mono=True)


def _errors(path, cfg: TrackerConfig) -> tuple[list[float], str]:
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    errs, res = [], None
    for fr, t in zip(seq, seq.truth):
        res = tr.update(fr.left)
        p, q = res.points["thumb"], t["points"]["thumb"]["left"]
        errs.append(float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf"))
    return errs, res.state


def test_thumb_rim_config_validated():
    assert TrackerConfig().thumb_rim_on
    assert not TrackerConfig(method="paper").thumb_rim_on
    with pytest.raises(Exception):
        TrackerConfig(thumb_rim_fill=0.0)
    with pytest.raises(Exception):
        TrackerConfig(thumb_rim_gate_r=0.0)


def test_rim_tip_on_a_surface_as_bright_as_itself():
    # a bright finger ending in a half-disc at (60, 50) pointing left (-u), outlined by a dark
    # rim, on a surface of the same grey: the plain templates see nothing, the rim finds the tip
    r = 10.0
    img = np.full((100, 120), 180, np.uint8)
    cv2.ellipse(img, (60, 50), (10, 10), 0, 90, 270, 90, 2, cv2.LINE_AA)
    cv2.line(img, (60, 40), (110, 40), 90, 2, cv2.LINE_AA)
    cv2.line(img, (60, 60), (110, 60), 90, 2, cv2.LINE_AA)
    ex = Extractor(TrackerConfig(), r, 1)
    cands = ex.rim_tips(img, (0, 0))
    assert cands
    best = min(cands, key=lambda c: np.linalg.norm(c.uv - (60, 50)))
    assert np.linalg.norm(best.uv - (60, 50)) < 1.5
    assert best.rim and best.score == max(c.score for c in cands)


def test_closed_thumb_ends_nearer_its_tip_with_the_rim_search(closing_thumb):
    # the generic rim search alone (thumb_follow off; tests/test_track_thumb_follow.py has the
    # thumb's own search): on this render the tip is followed part of the way over the palm and
    # then slips to another rim; without the search it stays where it left the background
    on, state = _errors(closing_thumb, TrackerConfig(thumb_follow=False))
    off, _ = _errors(closing_thumb, TrackerConfig(thumb_rim=False))
    assert state == "tracking"
    assert min(off[-10:]) > 15.0  # what the rim search is for
    assert np.mean(on[-10:]) < 0.75 * np.mean(off[-10:])
