"""A folded tip over the surface below it (issue #3/#6, "the lowest end wins"): the bright end that
wins a fold search below a dark seam is the thumb lying across the palm, and the seam is the
folded cap's shaded underside; ``fold_seam_place`` puts the tip above the seam's lower edge,
``fold_seam_centre`` centres it between the cap's sides, ``fold_seam_hold`` keeps the settle
search from moving it to a lower end. Seeded stereo renders of the 17-movement generator as the
benchmark renders them (noise-free); truth from truth.jsonl; the keys on by default."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Candidate
from handmimic.vision.tracker import FingertipTracker

SEAM = {"fold_seam_place": 0.8, "fold_seam_centre": True, "fold_seam_hold": True}
OFF = {"fold_seam_place": 0.0, "fold_seam_centre": False, "fold_seam_hold": False}


@pytest.fixture(scope="module")
def thumb_index(render_seq):
    return render_seq("TI", 1)  # the index folds onto the thumb crossing below it


def _run(path, cfg: TrackerConfig, view: str):
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = None
    for fr in seq:
        res = tr.update(getattr(fr, view))
    return tr, res, seq


def _err(res, seq, name, view) -> float:
    p, q = res.points.get(name), seq.truth[-1]["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_keys_default_on_and_validated():
    cfg = TrackerConfig()
    assert cfg.fold_seam_place == 0.8 and cfg.fold_seam_centre and cfg.fold_seam_hold
    cfg = TrackerConfig.from_dict(OFF)
    assert cfg.fold_seam_place == 0.0 and not cfg.fold_seam_centre and not cfg.fold_seam_hold
    for bad in ({"fold_seam_place": -1.0}, {"fold_seam_frac": 1.2}, {"fold_seam_reach_r": 0.1}):
        with pytest.raises(HandmimicError):
            TrackerConfig.from_dict(bad)


@pytest.mark.parametrize("view", ["left", "right"])
def test_folded_tip_above_the_seam_in_both_views(thumb_index, view):
    # without: the thumb's end below the index's shaded cap wins in both views, 10-11 px low
    # (measured 10.8 / 10.0 px); with: 0.7 / 1.4 px
    tr, res, seq = _run(thumb_index, TrackerConfig.from_dict(OFF), view)
    assert tr.folded["index"] and _err(res, seq, "index", view) > 8.0
    tr, res, seq = _run(thumb_index, TrackerConfig(), view)
    assert res.state == "tracking" and tr.folded["index"]
    assert _err(res, seq, "index", view) < 4.0
    # the other tips as without the keys (the middle and ring stay open)
    for name in ("middle", "ring"):
        assert _err(res, seq, name, view) < 3.0


def test_seam_place_moves_only_an_end_below_a_seam(thumb_index):
    # on the last frame: a candidate on the thumb's end below the truth moves up to within 3 px
    # of the true tip; one on the cap's own lit disc (no seam between it and the cap) stays
    seq = Sequence.open(thumb_index)
    tr = FingertipTracker(TrackerConfig.from_dict(SEAM))
    img = None
    for fr in seq:
        img = fr.right
        tr.update(img)
    t = np.asarray(seq.truth[-1]["points"]["index"]["right"], float)
    r = tr.hand.radius
    up = tr.hand.directions["index"]  # the open finger's direction (the hand does not turn in TI)
    low = Candidate(uv=t - 1.3 * r * up, direction=-up, score=0.5, count=3, radius=r, centroid=t - 1.3 * r * up)
    assert tr._seam_place(img, low, up, r)
    assert float(np.hypot(*(low.uv - t))) < 3.0
    own = Candidate(uv=t + 0.8 * r * up, direction=-up, score=0.5, count=3, radius=r, centroid=t + 0.8 * r * up)
    before = own.uv.copy()
    assert not tr._seam_place(img, own, up, r)
    assert np.array_equal(own.uv, before)


def test_paper_method_unchanged_by_the_seam_keys(thumb_index):
    a = _run(thumb_index, TrackerConfig(method="paper"), "right")[1]
    b = _run(thumb_index, TrackerConfig.from_dict({"method": "paper", **OFF}), "right")[1]
    assert a.points == b.points
