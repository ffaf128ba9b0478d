"""Session 8 speed work: ``fold_idle_folding`` spares fold searches and keeps the folded tip.
Ground truth: the rendered I seed 0 (the index folds over the palm)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.config import TrackerConfig


def test_fold_idle_folding_key():
    assert TrackerConfig().fold_idle_folding is False
    assert TrackerConfig.from_dict({"fold_idle_folding": True}).fold_idle_folding is True
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"fold_idle_foldng": True})


@pytest.fixture(scope="module")
def closing_index(render_seq):
    return render_seq("I", 0, frames=45, mono=True, antialias=0)


def _run(path, cfg, monkeypatch):
    """Track the left view; (last result, its truth, searches of a folding finger made)."""
    from handmimic.io.sequence import Sequence
    from handmimic.vision.tracker import FingertipTracker

    n = [0]
    cand = FingertipTracker._fold_candidate

    def counted(self, image, name, pred, palm, lost=False, settle=False):
        n[0] += not (lost or settle)
        return cand(self, image, name, pred, palm, lost, settle)

    monkeypatch.setattr(FingertipTracker, "_fold_candidate", counted)
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = None
    for fr in seq:
        res = tr.update(fr.left)
    monkeypatch.undo()
    return res, seq.truth[-1], n[0]


def test_fold_idle_folding_spares_searches_and_keeps_the_tips(closing_index, monkeypatch):
    off, truth, n_off = _run(closing_index, TrackerConfig(), monkeypatch)
    on, _, n_on = _run(closing_index, TrackerConfig(fold_idle_folding=True), monkeypatch)
    assert n_on < n_off
    for res in (off, on):
        assert res.state == "tracking"
        for k in ("index", "middle", "ring", "thumb"):
            p, q = res.points[k], truth["points"][k]["left"]
            assert p is not None and float(np.hypot(p[0] - q[0], p[1] - q[1])) < 4.0, k
