"""The folded middle and ring (issues #4, #6): the refined tracker's order check and fold search
on seeded stereo renders of the 17-movement generator (640x480, noise-free, as the benchmark
renders them); truth from truth.jsonl. Each case runs one view with the new key on (the default)
and off (the earlier behaviour), and asserts the failure it fixed (``order_home_r`` is off by
default: the cases set it to 1.5):

- ``fold_static_change``: R seed 4, left view: the ring's shaded cap came to rest on the lower
  palm's shading line, which the open hand showed already (``_was_there``), and was refused on
  every frame: the ring stayed on its knuckle, far above its tip;
  (only while no other long finger folds: IMR seed 14, left view, a crease darkened by the
  folding middle would be taken for the ring mid-fold, 15 px off);
- ``order_home_r``: TMR seed 3, left view: the thumb folded across the palm crossed the index's
  angle and the order check dropped the index (at its open-hand place) with it on every frame:
  with thumb, middle and ring folded the view went ``lost``;
- ``order_home_clear``: M seed 18, right view: the middle, lost mid-fold, took the still ring's tip
  and the ring slid onto the middle's knuckle;
- ``order_skip_folds``: TMR seed 19, left view: the middle's confirmed fold was dropped by the
  order check against the folded thumb beside it.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


def _run(path, view: str, cfg: TrackerConfig | None = None):
    """The tracker over one view of the sequence: (tracker, last ViewResult, last truth record)."""
    n = cv2.getNumThreads()
    cv2.setNumThreads(1)  # as the benchmarks (the correlation's rounding depends on it)
    try:
        seq = Sequence.open(path)
        tr = FingertipTracker(cfg)
        res = None
        for fr in seq:
            res = tr.update(getattr(fr, view))
        return tr, res, seq.truth[-1]
    finally:
        cv2.setNumThreads(n)


def _err(res, t, name, view) -> float:
    p, q = res.points.get(name), t["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_keys_default_and_validated():
    cfg = TrackerConfig()
    assert cfg.order_home_r == 0 and cfg.order_home_clear and cfg.order_skip_folds
    assert 0 < cfg.fold_static_change < 1
    off = TrackerConfig.from_dict({"order_home_r": 0, "fold_static_change": 0,
                                   "order_home_clear": False, "order_skip_folds": False})
    assert off.order_home_r == 0 and off.fold_static_change == 0
    with pytest.raises(HandmimicError, match="order_home_r"):
        TrackerConfig.from_dict({"order_home_r": -1})
    with pytest.raises(HandmimicError, match="fold_static_change"):
        TrackerConfig.from_dict({"fold_static_change": 1.5})


def test_static_change_sees_a_new_dark_disc():
    """``_static_change``: 0 for the set-up frame itself (at rest), the disc's darkening in grey
    levels once a dark disc is drawn there, shifted with the palm centre."""
    tr = FingertipTracker()
    img = np.full((120, 160), 200, np.uint8)

    class _Hand:
        radius, polarity = 8.0, 1

    tr.hand, tr._shape = _Hand(), img.shape
    tr._setup_image, tr._setup_palm = img, np.array([80.0, 60.0])
    uv, palm = np.array([90.0, 50.0]), np.array([84.0, 62.0])  # the palm moved by (4, 2)
    assert tr._static_change(img, uv, palm) == pytest.approx(0.0)
    now = img.copy()
    cv2.circle(now, (90, 50), 9, 80, -1)
    assert tr._static_change(now, uv, palm) == pytest.approx(120.0, abs=1.0)
    brighter = np.full_like(img, 230)
    assert tr._static_change(brighter, uv, palm) == pytest.approx(-30.0, abs=1e-6)


def test_fold_static_change_ring_cap_on_a_shading_line(render_seq):
    path = render_seq("R", 4)
    _, res, t = _run(path, "left")
    _, res0, _ = _run(path, "left", TrackerConfig.from_dict({"fold_static_change": 0.0}))
    assert res.state == "tracking" and res0.state == "tracking"
    assert _err(res, t, "ring", "left") < 5.0
    assert _err(res0, t, "ring", "left") > 20.0  # on its knuckle (77 px off)


def test_fold_static_change_not_while_a_neighbour_folds(render_seq):
    path = render_seq("IMR", 14)
    _, res, t = _run(path, "left")
    assert res.state == "tracking" and _err(res, t, "ring", "left") < 5.0


def test_order_home_keeps_the_index_beside_a_folded_thumb(render_seq):
    path = render_seq("TMR", 3)
    _, res, t = _run(path, "left", TrackerConfig.from_dict({"order_home_r": 1.5}))
    assert res.state == "tracking"
    assert _err(res, t, "index", "left") < 4.0
    # order_home_r off (the default) and the still-image coast rule off: the view is lost on the
    # closed hand's last frames (the tips coast; with still_coast_grey, the default, it is kept)
    _, res0, _ = _run(path, "left", TrackerConfig.from_dict({"still_coast_grey": 0.0}))
    assert res0.state == "lost"
    _, res1, _ = _run(path, "left")
    assert res1.state == "tracking"


def test_order_home_clear_keeps_the_ring_from_the_lost_middle(render_seq):
    path = render_seq("M", 18)
    _, res, t = _run(path, "right", TrackerConfig.from_dict({"order_home_r": 1.5}))
    _, res0, _ = _run(path, "right", TrackerConfig.from_dict({"order_home_r": 1.5, "order_home_clear": False}))
    assert _err(res, t, "ring", "right") < 2.0 and _err(res, t, "middle", "right") < 3.0
    assert _err(res0, t, "ring", "right") > 10.0


def test_order_skip_folds_keeps_the_middle_fold_beside_a_folded_thumb(render_seq):
    path = render_seq("TMR", 19)
    tr, res, t = _run(path, "left")
    _, res0, _ = _run(path, "left", TrackerConfig.from_dict({"order_skip_folds": False}))
    assert tr.folded["middle"] and _err(res, t, "middle", "left") < 10.0
    assert _err(res0, t, "middle", "left") > 20.0
