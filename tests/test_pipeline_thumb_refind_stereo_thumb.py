"""The thumb re-found as a pair of both views (``TrackerConfig.thumb_refind_stereo``,
:mod:`handmimic.vision.thumb_refind_stereo`). Ground truth: rendered TM seeds 12 and 10. In TM
seed 12 both trackers stay on the folded middle's outline (the last frame's thumb 28 / 38 px off,
~36 mm in 3-D); the re-found pair is the true cap in both views. In TM seed 10 the only pair
without the palm-plane test is a crease at the ring's base, 5 mm above the palm's plane (the true
tip ~30 mm)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import thumb_refind_stereo
from handmimic.vision.config import TrackerConfig


@pytest.fixture(scope="module")
def tm12(render_seq):
    return render_seq("TM", 12)


@pytest.fixture(scope="module")
def tm10(render_seq):
    return render_seq("TM", 10)


NO_FOLD = {"thumb_fold": None}  # PipelineConfig.thumb_fold (session 12) fixes these thumbs' 3-D without any re-find


def _last_thumb(path, tracker: dict, pipeline: dict | None = None) -> tuple[float, float, float]:
    """The last frame's thumb errors of a pipeline run: left px, right px, 3-D mm (inf when missing);
    ``pipeline``: more PipelineConfig settings."""
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence

    recs, _ = run_sequence_dir(path, {**(pipeline or {}), "tracker": tracker})
    t = Sequence.open(path).truth[-1]["points"]["thumb"]
    p = recs[-1]["points"]["thumb"]
    out = []
    for v in ("left", "right"):
        out.append(float("inf") if p[v] is None else float(np.hypot(p[v][0] - t[v][0], p[v][1] - t[v][1])))
    out.append(float("inf") if p["xyz"] is None else float(np.linalg.norm(np.subtract(p["xyz"], t["xyz"]))))
    return tuple(out)


def test_thumb_refind_stereo_config_validated():
    cfg = TrackerConfig()
    assert cfg.thumb_refind_stereo  # on by default, without partners (measured: see the module docstring)
    assert not cfg.thumb_refind_stereo_partner and cfg.thumb_refind_stereo_reach_mm == 8.0
    for bad in ({"thumb_refind_stereo_tol": 0.0}, {"thumb_refind_stereo_reach_mm": -1.0},
                {"thumb_refind_stereo_held_mm": -0.5}, {"thumb_refind_stereo_lift_mm": -2.0}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_refind_stereo": True, "thumb_refind_stereo_tol": 0.5}).thumb_refind_stereo_tol == 0.5


def test_both_views_refound_off_the_folded_middle(tm12):
    # (thumb_unreach and thumb_knuckle re-find it too)
    off = _last_thumb(tm12, {"thumb_refind_stereo": False, "thumb_unreach": False, "thumb_knuckle_r": 0.0}, NO_FOLD)
    on = _last_thumb(tm12, {}, NO_FOLD)  # the default: on, without partners
    partners = _last_thumb(tm12, {"thumb_refind_stereo_partner": True, "thumb_refind_stereo_reach_mm": 5.0}, NO_FOLD)
    assert off[0] > 15.0 and off[1] > 15.0 and off[2] > 20.0  # both views on the folded middle
    # thumb_fold (off by default): the same wrong 2-D, the tip from the fold posture (3.1 mm)
    fold = _last_thumb(tm12, {"thumb_refind_stereo": False, "thumb_unreach": False, "thumb_knuckle_r": 0.0},
                       {"thumb_fold": 30.0})
    assert fold[0] > 15.0 and fold[2] < 10.0
    assert on[0] < 5.0 and on[1] < 5.0 and on[2] < 15.0
    assert partners[0] < 5.0 and partners[1] < 5.0 and partners[2] < 15.0


def test_a_crease_on_the_palm_is_no_thumb(tm10):
    no_lift = _last_thumb(tm10, {"thumb_refind_stereo": True, "thumb_refind_stereo_lift_mm": 0.0}, NO_FOLD)
    on = _last_thumb(tm10, {"thumb_refind_stereo": True}, NO_FOLD)
    assert no_lift[2] > 25.0  # moved to the crease at the ring's base
    assert on[2] < 15.0


def test_paper_method_and_one_view_never_refind(tm12, monkeypatch):
    calls = []
    monkeypatch.setattr(thumb_refind_stereo, "apply", lambda *a, **k: calls.append(1) or [])
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    seq = Sequence.open(tm12)
    pipe = Pipeline(seq.rig, PipelineConfig.from_dict({"tracker": {"method": "paper", "thumb_refind_stereo": True}}))
    for fr in list(seq.frames())[:20]:
        pipe.process(fr)
    assert not calls
    assert not thumb_refind_stereo.active(pipe.left_tracker, None)
