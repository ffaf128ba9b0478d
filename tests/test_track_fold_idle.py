"""The settle search's idle skip (``fold_idle_every``, speed): a folded tip's settle search that
found nothing on ``fold_idle_after`` frames in a row runs on every n-th frame only until it finds
an end again.
Ground truth: the rendered I seed 0 (the index finger folds over the palm and rests there; the
folded tip's settle search then finds nothing frame after frame)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def closing_index(render_seq):
    return render_seq("I", 0, frames=45, mono=True, antialias=0)


def _run(path, cfg, monkeypatch):
    """Track the left view; returns (last result, its truth, fold searches run, frames skipped)."""
    n = {"search": 0, "skip": 0}
    search, cand = FingertipTracker._fold_search, FingertipTracker._fold_candidate

    def counted_search(self, *a, **k):
        before = n["search"]
        c = search(self, *a, **k)
        n["skip"] += n["search"] == before
        return c

    def counted_cand(self, *a, **k):
        n["search"] += 1
        return cand(self, *a, **k)

    monkeypatch.setattr(FingertipTracker, "_fold_search", counted_search)
    monkeypatch.setattr(FingertipTracker, "_fold_candidate", counted_cand)
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = None
    for fr in seq:
        res = tr.update(fr.left)
    monkeypatch.undo()
    return res, seq.truth[-1], n


def test_idle_keys_validated():
    assert TrackerConfig().fold_idle_every == 2 and TrackerConfig().fold_idle_settle_only
    assert TrackerConfig.from_dict({"fold_idle_every": 3, "fold_idle_after": 2}).fold_idle_every == 3
    for bad in ({"fold_idle_every": 0}, {"fold_idle_after": 0}, {"fold_idle_every": 1.5}, {"fold_idle_after": True}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)


def test_idle_skip_spares_searches_and_keeps_the_folded_tip(closing_index, monkeypatch):
    off, truth, n_off = _run(closing_index, TrackerConfig(fold_idle_every=1), monkeypatch)
    on, _, n_on = _run(closing_index, TrackerConfig(fold_idle_every=3), monkeypatch)
    assert n_off["skip"] == 0
    assert n_on["skip"] >= 5 and n_on["search"] + n_on["skip"] == n_off["search"]
    for res in (off, on):
        assert res.state == "tracking"
        for k in ("index", "middle", "ring", "thumb"):
            p, q = res.points[k], truth["points"][k]["left"]
            assert p is not None and float(np.hypot(p[0] - q[0], p[1] - q[1])) < 4.0, k
