"""The thumb folding across the palm followed by its own search (``thumb_follow``,
:mod:`handmimic.vision.thumb`): cap outlines on a masked, clipped black-hat, tracks of the tip.
Ground truth: the rendered T seed 0 (the thumb swings across the palm at ~20 px/frame and rests
there over the ring finger's base, grey on grey)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision import thumb
from handmimic.vision.config import TrackerConfig
from handmimic.vision.segment import feature_crop
from handmimic.vision.tracker import TIPS, FingertipTracker


@pytest.fixture(scope="module")
def closing_thumb(render_seq):
    return render_seq("T", 0)


def _run(path, view: str, cfg: TrackerConfig, each=None):
    """Track one view; returns (the last result, its truth, the tracker); ``each(frame, tr,
    image, truth)`` is called after every update."""
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = t = None
    for fr, t in zip(seq, seq.truth):
        img = fr.left if view == "left" else fr.right
        res = tr.update(img)
        if each is not None:
            each(res.frame, tr, img, t)
    return res, t, tr


def _err(res, truth, view, name) -> float:
    p, q = res.points[name], truth["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_thumb_follow_config_validated():
    assert TrackerConfig().thumb_follow_on
    assert not TrackerConfig(method="paper").thumb_follow_on
    assert not TrackerConfig(thumb_rim=False).thumb_follow_on  # part of the thumb's rim search
    assert not TrackerConfig(thumb_follow=False).thumb_follow_on
    for bad in ({"thumb_follow_gate_r": 0.0}, {"thumb_follow_sigma_r": -1.0}, {"thumb_follow_window_r": 0.0},
                {"thumb_follow_clip": 1.0}, {"thumb_follow_clip": -0.1}, {"thumb_follow_score_w": -1.0},
                {"thumb_follow_tracks": 0}, {"thumb_follow_tracks": 2.5}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_follow_tracks": 3}).thumb_follow_tracks == 3


def test_caps_found_where_the_plain_rims_are_not(closing_thumb):
    # right view, the thumb over the palm (frames 27-54), a window 3.5 tip radii around a point
    # within a radius of the true tip: the best cap of the masked, clipped black-hat is on the
    # true tip far more often than the best half-ring of the plain one (the background between
    # the fingers outweighs the cap's faint outline there)
    rng = np.random.default_rng(0)
    hits = {"cap": 0, "rim": 0, "n": 0}

    def each(f, tr, img, t):
        if f < 27 or tr.hand is None:
            return
        r = tr.hand.radius
        q = np.asarray(t["points"]["thumb"]["right"], float)
        c = q + rng.uniform(-1.0, 1.0, 2) * r
        h = int(3.5 * r)
        win = (int(c[0]) - h, int(c[1]) - h, int(c[0]) + h, int(c[1]) + h)
        caps = thumb.cap_tips(tr, img, win)
        rims = tr.extractor.rim_tips(feature_crop(img, tr.bg, win), win[:2], 0.3, k=12)
        hits["n"] += 1
        hits["cap"] += bool(caps) and np.hypot(*(caps[0].uv - q)) < 0.4 * r
        hits["rim"] += bool(rims) and np.hypot(*(rims[0].uv - q)) < 0.4 * r
        assert all(a.score >= b.score for a, b in zip(caps, caps[1:]))  # best first
        assert all(k.rim and k.edge_found for k in caps)

    _run(closing_thumb, "right", TrackerConfig(), each)
    assert hits["n"] == 28
    assert hits["cap"] >= 0.75 * hits["n"]
    assert hits["rim"] <= 0.4 * hits["n"]


@pytest.mark.parametrize("view", ["left", "right"])
def test_closed_thumb_followed_across_the_palm(closing_thumb, view):
    on, truth, tr = _run(closing_thumb, view, TrackerConfig())
    off, _, _ = _run(closing_thumb, view, TrackerConfig(thumb_follow=False))
    assert on.state == "tracking"
    assert _err(on, truth, view, "thumb") < 3.5  # within ~3 px of the rendered tip
    assert _err(off, truth, view, "thumb") > 15.0  # what the search is for
    assert thumb.engaged(tr)  # still following it over the palm
    # the others are not disturbed (the thumb lying across the palm crosses their angles: the
    # order check dropped the index's candidates until told so)
    for k in TIPS[1:]:
        assert _err(on, truth, view, k) < 2.0


def test_paper_method_has_no_thumb_search(closing_thumb):
    seen = []
    res, _, tr = _run(closing_thumb, "left", TrackerConfig(method="paper"),
                      lambda f, tr, img, t: seen.append(thumb.engaged(tr)))
    assert not any(seen) and getattr(tr, "_thumb", None) is None
