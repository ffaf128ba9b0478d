"""The thumb's cap re-found after a folding finger passed over it (``thumb_refind``,
:mod:`handmimic.vision.thumb_refind`). Ground truth: the rendered TI seed 18, right view: the
index folds over the thumb lying across the palm; without the re-find the tracker stays on the
folded index's knuckle (~43 px off the true tip to the end), its cap faces up and back while the
thumb's own cap comes out on the index's little-finger side, facing across the palm."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision import thumb_refind
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def ti18(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence
    return generate_sequence("TI", 18, tmp_path_factory.mktemp("thumb_refind") / "TI_s18", progress=False)


def _final_thumb_err(path, cfg: TrackerConfig, view: str = "right") -> float:
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = t = None
    for fr, t in zip(seq, seq.truth):
        res = tr.update(fr.left if view == "left" else fr.right)
    p, q = res.points["thumb"], t["points"]["thumb"][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_thumb_refind_config_validated():
    assert not TrackerConfig().thumb_refind  # off by default (measured: see the module docstring)
    for bad in ({"thumb_refind_palm_r": 0.0}, {"thumb_refind_window_r": -1.0}, {"thumb_refind_face": 1.5},
                {"thumb_refind_own_face": -2.0}, {"thumb_refind_score": 1.0}, {"thumb_refind_dist_w": -0.1},
                {"thumb_refind_inner_r": -1.0}, {"thumb_refind_arrive": -0.1}, {"thumb_refind_arrive_frames": 0},
                {"thumb_refind_arrive_frames": 2.5}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_refind": True, "thumb_refind_window_r": 6}).thumb_refind_window_r == 6


def test_thumb_refound_beside_the_folded_index(ti18):
    off = _final_thumb_err(ti18, TrackerConfig())
    on = _final_thumb_err(ti18, TrackerConfig(thumb_refind=True))
    assert off > 20.0  # on the folded index's knuckle
    assert on < 5.0


def test_paper_method_never_refinds(ti18, monkeypatch):
    calls = []
    monkeypatch.setattr(thumb_refind, "apply", lambda *a, **k: calls.append(1) or False)
    seq = Sequence.open(ti18)
    tr = FingertipTracker(TrackerConfig(method="paper", thumb_refind=True))
    for fr in list(seq)[:30]:
        tr.update(fr.right)
    assert not calls
