"""``TrackerConfig.thumb_unreach_epi_r`` (session 23, :mod:`handmimic.vision.thumb_unreach`): the re-find
also runs while the two views' held thumb points lie farther than that many tip radii off each other's
epipolar line, even where their triangulated midpoint is a point the thumb chain reaches. The stubbed
test checks the trigger on fixed options (the held pair reachable, on or off its line)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import thumb_unreach as U
from handmimic.vision.config import TrackerConfig


def test_key_checked_and_off_by_default():
    assert TrackerConfig().thumb_unreach_epi_r == 0.0
    assert TrackerConfig.from_dict({"thumb_unreach_epi_r": 2}).thumb_unreach_epi_r == 2.0
    for bad in (-0.5, float("nan")):
        with pytest.raises(HandmimicError, match="thumb_unreach_epi_r"):
            TrackerConfig(thumb_unreach_epi_r=bad)


def _tracker(cfg):
    kf = SimpleNamespace(statePost=np.zeros((4, 1), np.float32))
    return SimpleNamespace(cfg=cfg, hand=SimpleNamespace(radius=9.0, palm_radius=40.0), finger_lost={},
                           filters={"thumb": SimpleNamespace(kf=kf)}, _thumb={"hyps": []}, frame=0)


def _stub_run(monkeypatch, key_r: float, held_epi_px: float):
    """Two frames of :func:`U.apply` on stubbed views: held points left (100, 100), right (60, 100), each
    view one cap facing across, left (130, 100), right (90, 100); the held pair ``held_epi_px`` off its
    epipolar line and 2 mm from a thumb posture, the caps' pair on its line and reached, every mixed pair
    far off its line. Returns the views moved on the second frame and both points."""
    held = {"left": np.array([100.0, 100.0]), "right": np.array([60.0, 100.0])}
    caps = {"left": [(np.array([130.0, 100.0]), 0.6)], "right": [(np.array([90.0, 100.0]), 0.6)]}
    cfg = TrackerConfig(thumb_unreach_coast=0, thumb_unreach_epi_r=key_r)
    lt, rt = _tracker(cfg), _tracker(cfg)
    monkeypatch.setattr(U, "_caps", lambda tr, image, res: caps["left" if tr is lt else "right"])

    def epi(rig, a, b):
        if a[0] == 100.0 and b[0] == 60.0:
            return held_epi_px
        return 0.0 if (a[0] == 130.0 and b[0] == 90.0) else 50.0

    monkeypatch.setattr(U, "_epi", epi)
    monkeypatch.setattr(U, "palm_height", lambda solver, X: 30.0)
    rig = SimpleNamespace(triangulate=lambda a, b: np.array([[a[0][0], 0.0, 600.0]]))
    monkeypatch.setattr(U, "held_reach", lambda solver, X, limit: 2.0 if X[0] == 100.0 else 0.0)
    solver = SimpleNamespace(_prev={})  # no previous solve: the ring gate is open
    state, moved = {}, None
    for fr in (1, 2):
        lt.frame = rt.frame = fr
        ress = [SimpleNamespace(state="tracking", points={"thumb": tuple(held[v])}, extra={"palm": (80.0, 100.0)})
                for v in ("left", "right")]
        moved = U.apply(lt, rt, ress[0], ress[1], (None, None), rig, state, z_ref=None, solver=solver)
    return moved, ress[0].points["thumb"], ress[1].points["thumb"], state


def test_a_held_pair_off_its_line_triggers_the_refind(monkeypatch):
    moved, left, right, state = _stub_run(monkeypatch, 0.0, 25.0)
    assert moved == [] and left == (100.0, 100.0)  # off: the held pair is reachable, no trigger
    moved, left, right, state = _stub_run(monkeypatch, 2.0, 25.0)
    assert moved == ["left", "right"] and left == (130.0, 100.0) and right == (90.0, 100.0)  # 25 px > 2 x 9
    assert state["epi_at"] == 2
    moved, left, right, state = _stub_run(monkeypatch, 2.0, 10.0)
    assert moved == [] and "epi_at" not in state  # 10 px < 18: the held pair stands
