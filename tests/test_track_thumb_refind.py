"""The thumb's cap re-found after a folding finger passed over it (``thumb_refind``,
:mod:`handmimic.vision.thumb_refind`). Ground truth: the rendered TI seed 18, right view: the
index folds over the thumb lying across the palm; without the re-find the tracker stays on the
folded index's knuckle (~43 px off the true tip to the end), its cap faces up and back while the
thumb's own cap comes out on the index's little-finger side, facing across the palm."""

from __future__ import annotations

import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision import thumb_refind
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def ti18(render_seq):
    return render_seq("TI", 18)


def test_thumb_refind_config_validated():
    assert not TrackerConfig().thumb_refind  # off by default (measured: see the module docstring)
    for bad in ({"thumb_refind_palm_r": 0.0}, {"thumb_refind_window_r": -1.0}, {"thumb_refind_face": 1.5},
                {"thumb_refind_own_face": -2.0}, {"thumb_refind_score": 1.0}, {"thumb_refind_dist_w": -0.1},
                {"thumb_refind_inner_r": -1.0}, {"thumb_refind_arrive": -0.1}, {"thumb_refind_arrive_frames": 0},
                {"thumb_refind_arrive_frames": 2.5}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_refind": True, "thumb_refind_window_r": 6}).thumb_refind_window_r == 6


def test_thumb_refound_beside_the_folded_index(ti18, last_thumb_err):
    off = last_thumb_err(ti18, TrackerConfig(), "right")
    on = last_thumb_err(ti18, TrackerConfig(thumb_refind=True), "right")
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


# --- the occluder gate (thumb_refind_occluder_r, session 7 round 2) ---------------------------------

@pytest.fixture(scope="module")
def tr1(render_seq):
    return render_seq("TR", 1)


def _refinds(path, cfg: TrackerConfig, view: str, frames: int, monkeypatch) -> list[int]:
    """The frames at which thumb_refind moved the thumb's point in one view's tracker."""
    fired, orig = [], thumb_refind.apply
    monkeypatch.setattr(thumb_refind, "apply",
                        lambda tr, *a: (orig(tr, *a) and (fired.append(tr.frame) or True)) or False)
    tr = FingertipTracker(cfg)
    for fr in list(Sequence.open(path))[:frames]:
        tr.update(fr.left if view == "left" else fr.right)
    return fired


def test_occluder_gate_validated():
    assert TrackerConfig().thumb_refind_occluder_r == 0.0  # no gate unless asked
    for bad in ({"thumb_refind_occluder_r": -0.5}, {"thumb_refind_occluder_up": 0.0}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)


def test_occluder_gate_keeps_a_right_thumb_beside_the_folded_ring(tr1, monkeypatch):
    # TR seed 1: the thumb rests, correctly tracked, at the folded ring's tip and shows an edge facing
    # back; ungated, a cap facing across 2.9 tip radii toward the thumb's own side (left view: 7 radii
    # past the ring) takes it (22 / 54 px jumps). No finger runs through the held point with that cap
    # beyond it: the gate keeps it.
    for view in ("left", "right"):
        assert _refinds(tr1, TrackerConfig(thumb_refind=True), view, 56, monkeypatch)
        assert not _refinds(tr1, TrackerConfig(thumb_refind=True, thumb_refind_occluder_r=1.5), view, 67,
                            monkeypatch)


def test_occluder_gate_still_refinds_beside_the_folded_index(ti18, last_thumb_err):
    # TI seed 18, right view: the held point lies on the folded index (0.1 tip radii across it, not
    # flagged folded there), the true cap 3.9 radii past it on the little-finger side.
    on = last_thumb_err(ti18, TrackerConfig(thumb_refind=True, thumb_refind_occluder_r=1.5), "right")
    assert on < 5.0
