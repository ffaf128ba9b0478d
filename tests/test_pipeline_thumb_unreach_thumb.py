"""The thumb re-found while its held pair is unreachable (``TrackerConfig.thumb_unreach``,
:mod:`handmimic.vision.thumb_unreach`). Ground truth: rendered TIM seed 3, where the thumb's tip
slides under the folding index and middle and comes out on the middle's little-finger side; both
trackers' thumbs stay on the folded fingers (the last frame 45 / 44 px off, ~28 mm in 3-D) and
their pair is 18-22 mm from every thumb posture; the re-found pair is the true cap in both views."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import thumb_refind_stereo, thumb_unreach
from handmimic.vision.config import TrackerConfig


@pytest.fixture(scope="module")
def tim3(render_seq):
    return render_seq("TIM", 3)


def _last(path, tracker: dict, pipeline: dict | None = None):
    """A pipeline run: (the last frame's thumb record, its truth, the pipeline); ``pipeline``: more
    PipelineConfig settings."""
    import cv2

    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    cv2.setNumThreads(1)
    seq = Sequence.open(path)
    pipe = Pipeline(seq.rig, PipelineConfig.from_dict({**(pipeline or {}), "tracker": tracker}))
    rec = None
    for fr in seq.frames():
        rec = pipe.process(fr).record
    return rec["points"]["thumb"], seq.truth[-1]["points"]["thumb"], pipe


NO_FOLD = {"thumb_fold": None}  # PipelineConfig.thumb_fold (session 12) fixes these thumbs' 3-D without any re-find


def _run(path, tracker: dict, pipeline: dict | None = None):
    """A pipeline run: (the last frame's thumb errors left px, right px, 3-D mm (inf when missing), pipeline)."""
    p, t, pipe = _last(path, tracker, pipeline)
    out = []
    for v in ("left", "right"):
        out.append(float("inf") if p[v] is None else float(np.hypot(p[v][0] - t[v][0], p[v][1] - t[v][1])))
    out.append(float("inf") if p["xyz"] is None else float(np.linalg.norm(np.subtract(p["xyz"], t["xyz"]))))
    return tuple(out), pipe


def test_thumb_unreach_config_validated():
    cfg = TrackerConfig()
    assert cfg.thumb_unreach and cfg.thumb_unreach_lost  # on since session 10 (with thumb_unreach_ring_deg)
    assert cfg.thumb_unreach_mm == 12.0 and cfg.thumb_unreach_reach_mm == 5.0
    for bad in ({"thumb_unreach_mm": 0.0}, {"thumb_unreach_reach_mm": -1.0}, {"thumb_unreach_window_r": 0.0}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_unreach": True, "thumb_unreach_mm": 20.0}).thumb_unreach_mm == 20.0


def test_thumb_off_the_folded_fingers_refound(tim3):
    off, _ = _run(tim3, {"thumb_unreach": False}, NO_FOLD)
    on, pipe = _run(tim3, {"thumb_unreach": True}, NO_FOLD)
    assert off[0] > 25.0 and off[1] > 25.0 and off[2] > 20.0  # both views on the folded fingers
    # thumb_fold (off by default): the same wrong 2-D, the tip from the fold posture (2.7 mm)
    fold, _ = _run(tim3, {"thumb_unreach": False}, {"thumb_fold": 30.0})
    assert fold[0] > 25.0 and fold[2] < 10.0
    assert on[0] < 5.0 and on[1] < 5.0 and on[2] < 15.0
    # held_reach: the full search (thumb_refind_stereo.thumb_reach) above its limit, an upper bound below it
    solver = pipe.solver
    from handmimic.io.sequence import Sequence
    truth = np.asarray(Sequence.open(tim3).truth[-1]["points"]["thumb"]["xyz"], float)
    far = truth + np.array([0.0, 0.0, 80.0])
    assert thumb_unreach.held_reach(solver, far, 0.0) == pytest.approx(thumb_refind_stereo.thumb_reach(solver, far), abs=1e-6)
    assert thumb_unreach.held_reach(solver, far, 0.0) > 20.0
    assert thumb_unreach.held_reach(solver, truth, 1e9) >= thumb_refind_stereo.thumb_reach(solver, truth) - 1e-6
    assert thumb_refind_stereo.thumb_reach(solver, truth) < 5.0


def test_paper_method_and_one_view_never_refind(tim3, monkeypatch):
    calls = []
    monkeypatch.setattr(thumb_unreach, "apply", lambda *a, **k: calls.append(1) or [])
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    seq = Sequence.open(tim3)
    pipe = Pipeline(seq.rig, PipelineConfig.from_dict({"tracker": {"method": "paper", "thumb_unreach": True}}))
    for fr in list(seq.frames())[:20]:
        pipe.process(fr)
    assert not calls
    assert not thumb_unreach.active(pipe.left_tracker, None)


@pytest.fixture(scope="module")
def tim10(render_seq):
    return render_seq("TIM", 10)


def test_a_lost_view_refound_with_thumb_unreach_lost(tim10):
    """TIM seed 10: the right tracker loses its thumb at frame 37 (the left view's lists the true cap
    from frame 41); only with thumb_unreach_lost does the pair come back."""
    held, _ = _run(tim10, {"thumb_unreach": True, "thumb_unreach_lost": False}, NO_FOLD)
    lost, pipe = _run(tim10, {"thumb_unreach": True, "thumb_unreach_lost": True}, NO_FOLD)
    assert held[2] > 30.0
    assert lost[0] < 5.0 and lost[1] < 5.0 and lost[2] < 15.0
    assert not pipe.right_tracker.finger_lost["thumb"]
