"""Frames tracked while a finger folds (issue #3, one view): a coasting finger looked for again
in a small full-resolution window (``coast_rescan_r``), and of two merged filters the one off its
own finger's axis dropped (``merge_axis_r``). A seeded mono render of the 17-movement generator
as ``bench_tracker.py`` renders it, Gaussian noise added as there; truth from truth.jsonl."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS, FingertipTracker


@pytest.fixture(scope="module")
def ring_s0(render_seq):
    return render_seq("R", 0, mono=True)


def _frames(path, noise: float, seed: int = 0):
    import cv2
    seq = Sequence.open(path)
    rng = np.random.default_rng(1000 + seed)  # as bench_tracker.py
    out = []
    for fr in seq:
        f = fr.left if fr.left.ndim == 2 else cv2.cvtColor(fr.left, cv2.COLOR_BGR2GRAY)
        out.append(np.clip(f + rng.normal(0, noise, f.shape) + 0.5, 0, 255).astype(np.uint8) if noise else f)
    return out, seq.truth


def _run(frames, cfg):
    import cv2
    cv2.setNumThreads(1)
    tr = FingertipTracker(cfg)
    return tr, [tr.update(f) for f in frames]


def _tracked(results) -> float:
    return float(np.mean([r.state == "tracking" and all(r.points.get(k) is not None for k in TIPS)
                          for r in results]))


def test_keys_default_and_validated():
    cfg = TrackerConfig()
    assert cfg.coast_rescan_r == 0 and cfg.merge_axis_r == 0  # both opt-in (config.py)
    for bad in ({"coast_rescan_r": -1.0}, {"merge_axis_r": -0.5}):
        with pytest.raises(HandmimicError):
            TrackerConfig.from_dict(bad)


def test_the_folding_ring_is_not_lost_mid_fold(ring_s0):
    frames, truth = _frames(ring_s0, 8.0)
    # (the default: off; fold_static_change and order_skip_folds, newer, off too: with them the
    # ring is lost on fewer frames, 95.6 % of frames with all four tips)
    _, off = _run(frames, TrackerConfig(fold_static_change=0.0, order_skip_folds=False))
    tr, on = _run(frames, TrackerConfig(coast_rescan_r=2.5))
    # without the rescan the ring's filter coasts off the hand as the tip starts to curl and the
    # finger is lost for several frames; with it every frame has all four tips
    assert _tracked(off) < 0.95
    assert _tracked(on) == 1.0
    # ... and the points are the tips (noise 8): the ring's median error stays small, and it
    # ends folded on its tip
    e = [float(np.hypot(*(np.asarray(r.points["ring"]) - t["points"]["ring"]["left"]))) for r, t in zip(on, truth)]
    assert np.median(e) < 2.0
    assert tr.folded["ring"] and e[-1] < 5.0


def test_merge_keeps_the_filter_on_its_axis():
    # two filters of index..ring merged: the one off its own finger's line is dropped whatever
    # the coasting counts say; the thumb (no axis line) and close calls keep the count rule
    tr = FingertipTracker(TrackerConfig(merge_axis_r=0.5))

    class Hand:
        radius, palm_centre = 10.0, np.array([100.0, 200.0])
        tips = {"index": np.array([80.0, 100.0]), "middle": np.array([100.0, 90.0]),
                "ring": np.array([120.0, 100.0])}
        directions = {k: np.array([0.0, -1.0]) for k in ("index", "middle", "ring")}

    tr.hand, tr._turn_est = Hand(), 0.0
    palm = Hand.palm_centre
    # the middle folded onto the ring's tip, 20 px (2 radii) right of its line; the ring on its own
    pos = {"middle": np.array([120.0, 150.0]), "ring": np.array([121.0, 152.0])}
    assert tr._merge_axis_drop("middle", "ring", "ring", pos, palm) == "middle"
    assert tr._merge_axis_drop("middle", "ring", "middle", pos, palm) == "middle"
    # between the two lines: too close to call, the given choice stands
    pos = {"middle": np.array([110.0, 150.0]), "ring": np.array([111.0, 150.0])}
    assert tr._merge_axis_drop("middle", "ring", "ring", pos, palm) == "ring"
    assert tr._merge_axis_drop("middle", "ring", "middle", pos, palm) == "middle"
    pos = {"thumb": np.array([120.0, 150.0]), "ring": np.array([121.0, 152.0])}
    assert tr._merge_axis_drop("thumb", "ring", "thumb", pos, palm) == "thumb"


def test_paper_method_unchanged_by_the_keys(ring_s0):
    frames, _ = _frames(ring_s0, 0.0)
    frames = frames[:45]
    _, a = _run(frames, TrackerConfig(method="paper", coast_rescan_r=0.0, merge_axis_r=0.0))
    _, b = _run(frames, TrackerConfig(method="paper", coast_rescan_r=3.0, merge_axis_r=1.0))
    for ra, rb in zip(a, b):
        assert ra.state == rb.state
        for k in ("thumb", "index", "middle", "ring", "wrist"):
            pa, pb = ra.points.get(k), rb.points.get(k)
            assert (pa is None) == (pb is None)
            if pa is not None:
                assert np.allclose(pa, pb, atol=1e-6)
