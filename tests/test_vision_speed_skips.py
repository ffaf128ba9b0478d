"""Speed skips of the refined tracker that change what it computes, not what it should find:
``thumb_rim_follow_skip`` (off by default; no rim search in the thumb's Kalman window on the frames
:func:`handmimic.vision.thumb.follow` runs its own cap search). Ground truth: the rendered T
seed 0 (the thumb swings across the palm and rests over the ring finger's base)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision import thumb
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Extractor
from handmimic.vision.tracker import TIPS, FingertipTracker


@pytest.fixture(scope="module")
def closing_thumb(render_seq):
    return render_seq("T", 0)


def _track(path, view, cfg, monkeypatch):
    """Track one view, counting the rim searches of the thumb's window and of thumb.follow's caps
    on the frames follow ran; returns (last result, its truth, counts)."""
    counts = {"window": 0, "caps": 0, "follow_frames": 0}
    in_caps = {"on": False}
    rim_tips, cap_tips, follow = Extractor.rim_tips, thumb.cap_tips, thumb.follow

    def rim_counted(self, *a, **k):
        counts["caps" if in_caps["on"] else "window"] += 1
        return rim_tips(self, *a, **k)

    def caps_marked(*a, **k):
        in_caps["on"] = True
        try:
            return cap_tips(*a, **k)
        finally:
            in_caps["on"] = False

    def follow_counted(tr, *a, **k):
        follow(tr, *a, **k)
        counts["follow_frames"] += thumb.engaged(tr)

    monkeypatch.setattr(Extractor, "rim_tips", rim_counted)
    monkeypatch.setattr(thumb, "cap_tips", caps_marked)
    monkeypatch.setattr(thumb, "follow", follow_counted)
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = t = None
    for fr, t in zip(seq, seq.truth):
        res = tr.update(fr.left if view == "left" else fr.right)
    monkeypatch.undo()
    return res, t, counts


def _err(res, truth, view, name) -> float:
    p, q = res.points[name], truth["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_skip_is_off_by_default_and_configurable():
    assert not TrackerConfig().thumb_rim_follow_skip
    assert TrackerConfig.from_dict({"thumb_rim_follow_skip": True}).thumb_rim_follow_skip
    assert "thumb_rim_follow_skip" in TrackerConfig().to_dict()


@pytest.mark.parametrize("view", ["left", "right"])
def test_window_rim_search_skipped_while_follow_runs_and_thumb_still_found(closing_thumb, view, monkeypatch):
    on, truth, c_on = _track(closing_thumb, view, TrackerConfig(thumb_rim_follow_skip=True), monkeypatch)
    off, _, c_off = _track(closing_thumb, view, TrackerConfig(thumb_rim_follow_skip=False), monkeypatch)
    assert c_on["follow_frames"] >= 10 and c_off["follow_frames"] >= 10  # follow ran over the palm
    assert c_on["caps"] > 0 and c_off["caps"] > 0
    assert c_on["window"] == 0  # the skip: no rim search of the Kalman window while follow runs
    assert c_off["window"] >= 10  # without it, one a frame
    for res in (on, off):
        assert res.state == "tracking"
        assert _err(res, truth, view, "thumb") < 3.5  # within ~3 px of the rendered tip either way
        for k in TIPS[1:]:
            assert _err(res, truth, view, k) < 2.0
