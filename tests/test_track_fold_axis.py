"""A folding finger's filter must not take its neighbour's tip (issues #3, #6): in the oblique
right view of TM seed 0 the folding middle's filter climbed the ring finger onto the ring's tip,
the ring's filter was dropped as merged and then took the folded middle's end for its own
(``axis_check_r``, opt-in); a fast fold's coasting filter is looked for folded along the
whole axis line (``fold_coast_band``, off by default). A seeded stereo render of the
17-movement generator as the benchmark renders it, noise-free; truth from truth.jsonl."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.config import TrackerConfig
from test_track_fold_bright import _err, _run  # track one view to its last frame; a tip's px error


@pytest.fixture(scope="module")
def thumb_middle(render_seq):
    return render_seq("TM", 0)


def test_axis_keys_default_and_validated():
    cfg = TrackerConfig()
    assert cfg.axis_check_r == 0 and cfg.axis_near_r > 0 and cfg.fold_coast_band == 0
    for bad in ({"axis_check_r": -1.0}, {"axis_near_r": -0.1}, {"axis_check_max_turn": -5.0},
                {"fold_coast_band": -1}):
        with pytest.raises(HandmimicError):
            TrackerConfig.from_dict(bad)


AXIS = {"axis_check_r": 2.0}


def test_ring_keeps_its_tip_while_the_middle_folds(thumb_middle):
    tr, res, t = _run(thumb_middle, TrackerConfig(**AXIS))
    assert res.state == "tracking"
    assert _err(res, t, "ring") < 3.0  # the ring stays extended: its tip, not the folded middle's end
    assert not tr.folded["ring"]
    assert _err(res, t, "index") < 3.0


def test_without_the_axis_check_the_ring_is_taken_over(thumb_middle):
    tr, res, t = _run(thumb_middle)  # (the default: no axis check)
    # the middle's filter ends on the ring's tip, the ring's on the folded middle's end
    p = np.asarray(res.points["middle"], float)
    assert float(np.hypot(*(p - np.asarray(t["points"]["ring"]["right"])))) < 6.0
    assert _err(res, t, "ring") > 50.0


def test_coasting_fast_fold_is_found_folded(thumb_middle):
    tr, res, t = _run(thumb_middle, TrackerConfig(fold_coast_band=3, **AXIS))
    assert tr.folded["middle"] and _err(res, t, "middle") < 10.0
    assert _err(res, t, "ring") < 3.0
    # without it the middle's filter coasts where the fold began, far above its folded tip
    tr0, res0, _ = _run(thumb_middle, TrackerConfig(**AXIS))
    assert _err(res0, t, "middle") > 60.0


def test_paper_method_unchanged_by_the_axis_keys(thumb_middle):
    _, a, t = _run(thumb_middle, TrackerConfig(method="paper"))
    _, b, _ = _run(thumb_middle, TrackerConfig(method="paper", fold_coast_band=3, **AXIS))
    for k in ("thumb", "index", "middle", "ring", "wrist"):
        p, q = a.points.get(k), b.points.get(k)
        assert (p is None) == (q is None)
        if p is not None:
            assert np.allclose(p, q, atol=1e-6)
