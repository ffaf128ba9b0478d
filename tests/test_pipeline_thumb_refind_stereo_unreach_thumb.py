"""``TrackerConfig.thumb_refind_stereo_unreach_mm`` (session 23, :mod:`handmimic.vision.thumb_refind_stereo`):
while the held pair triangulates farther than that from every thumb posture, a re-found pair must not keep
either view's held point where thumb_unreach may repair the held pair (the ring open). Ground truth:
rendered TM seed 6, where at frame 45 the left view's triggered search pairs a cap 28 px off the tip with the right view's held point (24.8 px off) and moves the left view
off the true cap (1.1 px); the held pair is 18.5 px off its epipolar line, 33.8 mm from every thumb
posture. The stubbed test checks the rule itself: the same options, the held pair reachable or not."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import thumb_refind_stereo as rs
from handmimic.vision.config import TrackerConfig


def test_key_checked_and_on_by_default():
    assert TrackerConfig().thumb_refind_stereo_unreach_mm == 12.0  # on (session 23)
    assert TrackerConfig.from_dict({"thumb_refind_stereo_unreach_mm": 12}).thumb_refind_stereo_unreach_mm == 12.0
    for bad in (-1.0, float("nan")):
        with pytest.raises(HandmimicError, match="_unreach_mm"):
            TrackerConfig(thumb_refind_stereo_unreach_mm=bad)


def _tracker(cfg):
    kf = SimpleNamespace(statePost=np.zeros((4, 1), np.float32))
    return SimpleNamespace(cfg=cfg, hand=SimpleNamespace(radius=9.0), filters={"thumb": SimpleNamespace(kf=kf)},
                           _thumb={"hyps": []}, frame=0)


def _stub_run(monkeypatch, key_mm: float, held_reach_mm: float, solver=None):
    """Two frames of :func:`rs.apply` on stubbed views: the left view triggered with one candidate at
    (200, 100), the right view untriggered holding (150, 100), the left's held point (180, 100). Every pair
    lies on its epipolar line and above the palm; the held pair's reach is ``held_reach_mm``, the
    candidate's pair reaches 0 mm. Returns the views moved on the second frame and the left point."""
    held_l, held_r, cand = np.array([180.0, 100.0]), np.array([150.0, 100.0]), np.array([200.0, 100.0])
    views = {"left": (True, held_l, [(cand, 0.6)]), "right": (False, held_r, [])}
    cfg = TrackerConfig(thumb_refind_stereo_unreach_mm=key_mm)
    lt, rt = _tracker(cfg), _tracker(cfg)
    monkeypatch.setattr(rs, "_view", lambda tr, image, res, hist: views["left" if tr is lt else "right"])
    monkeypatch.setattr(rs, "_epi", lambda rig, a, b: 0.0)
    monkeypatch.setattr(rs, "palm_height", lambda solver, X: 30.0)
    # the triangulated point carries the left point's x: the held pair's is 180, the candidate's 200
    rig = SimpleNamespace(triangulate=lambda a, b: np.array([[a[0][0], 0.0, 600.0]]))
    monkeypatch.setattr(rs, "thumb_reach", lambda solver, X: held_reach_mm if abs(X[0] - 180.0) < 1e-9 else 0.0)
    state, moved = {}, None
    for fr in (1, 2):
        lt.frame = rt.frame = fr
        lres = SimpleNamespace(state="tracking", points={"thumb": tuple(held_l)})
        rres = SimpleNamespace(state="tracking", points={"thumb": tuple(held_r)})
        moved = rs.apply(lt, rt, lres, rres, (None, None), rig, state, z_ref=None,
                         solver=SimpleNamespace(_prev={}) if solver is None else solver)
    return moved, lres.points["thumb"], state


def test_no_pair_keeps_a_held_point_of_an_unreachable_held_pair(monkeypatch):
    moved, left, _ = _stub_run(monkeypatch, 0.0, 33.8)
    assert moved == ["left"] and left == (200.0, 100.0)  # off: the candidate paired with the right's held point
    moved, left, state = _stub_run(monkeypatch, 12.0, 33.8)
    assert moved == [] and left == (180.0, 100.0)  # on: the held pair is unreachable, no pair keeps a held point
    assert state["refused_at"] == 2
    moved, left, state = _stub_run(monkeypatch, 12.0, 5.0)
    assert moved == ["left"] and "refused_at" not in state  # a reachable held pair: the rule does not act
    # the previous solve's ring folded (MCP + PIP 68.8 deg > thumb_unreach_ring_deg 40): thumb_unreach cannot
    # repair the held pair, so the rule does not act either
    folded = SimpleNamespace(_prev={"ring": (0.0, 0.6, 0.6)})
    moved, left, state = _stub_run(monkeypatch, 12.0, 33.8, solver=folded)
    assert moved == ["left"] and "refused_at" not in state


@pytest.fixture(scope="module")
def tm6(render_seq):
    return render_seq("TM", 6)


def test_the_right_left_view_kept_on_its_cap(tm6, thumb_moves_run):
    off, px_off, moves_off = thumb_moves_run(tm6, {"thumb_refind_stereo_unreach_mm": 0.0}, rs)
    on, px_on, moves_on = thumb_moves_run(tm6, {"thumb_refind_stereo_unreach_mm": 12.0}, rs)
    assert off > 20.0 and px_off[0] > 20.0  # the left view moved off its cap, the thumb fails
    assert any(v == ["left"] and el > 20.0 for _, v, el, _ in moves_off)
    assert moves_on == []  # the held pair is unreachable from frame 43 on: no pair keeps its held point
    assert on < 15.0 and px_on[0] < 3.0  # the left view stays on the true cap; the thumb passes
