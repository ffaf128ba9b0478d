"""The ring and the folded little finger as a third pair of fold_column (``TrackerConfig.fold_column_little``).

The little finger is tracked but not reported: its point is in ``ViewResult.extra["little"]``. In the fist
the ring's settle search can end on the little's cap (CH s11's left view: both points on the little's tip).
A synthetic rig with the end search stubbed, as in test_track_fold_column_tmr.py."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.vision import fold_column
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult

FOUR = ("index", "middle", "ring", "little")


class _Hand:
    radius = 8.0
    palm_radius = 30.0
    palm_centre = np.array([300.0, 300.0])
    tips = {"index": np.array([270.0, 150.0]), "middle": np.array([290.0, 140.0]),
            "ring": np.array([310.0, 150.0]), "little": np.array([330.0, 170.0])}
    directions = {k: np.array([0.0, -1.0]) for k in FOUR}


class _Tr:
    def __init__(self, pts: dict, folded: dict, little: bool):
        self.cfg = TrackerConfig(fold_column_r=1.0, fold_column_little=little)
        self.hand = _Hand()
        self._turn_est = 0.0
        self.frame = 5
        self.folded = {k: bool(folded.get(k)) for k in FOUR}
        self.finger_lost = {k: False for k in FOUR}
        self.missed = {k: 3 for k in FOUR}
        self.spin, self._fold_seen, self._folded_at = {}, {}, {}
        self.filters = {}
        for k, uv in pts.items():
            self.filters[k] = PointKalman()
            self.filters[k].init(np.asarray(uv, float))


def _res(pts, palm_x):
    res = ViewResult(0, "tracking", {k: (float(v[0]), float(v[1])) for k, v in pts.items() if k != "little"})
    res.extra = {"palm": (palm_x, 300.0), "little": tuple(map(float, pts["little"]))}
    return res


def _scene(little=True):
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    folded = {"middle": True, "ring": True, "little": True}
    # left view: ring and little folded on their own columns (x 310, 330) at row 250
    Lp = {"index": np.array([270.0, 150.0]), "middle": np.array([290.0, 250.0]), "ring": np.array([310.0, 250.0]),
          "little": np.array([330.0, 250.0])}
    # right view (70 px disparity): the little on its column, the ring on the little's column, a bit higher
    Rp = {"index": np.array([200.0, 150.0]), "middle": np.array([220.0, 250.0]), "ring": np.array([259.0, 244.0]),
          "little": np.array([260.0, 250.0])}
    z_ref = float(rig.triangulate(Lp["ring"][None], np.array([[240.0, 250.0]]))[0, 2])
    lt, rt = _Tr(Lp, folded, little), _Tr(Rp, folded, little)
    return rig, lt, rt, _res(Lp, 300.0), _res(Rp, 230.0), z_ref


def test_ring_on_the_little_moved_back(monkeypatch):
    got = {}

    def search(tr, image, name, rig, uv_w, w, v, expect, n, z_ref, tol, away, min_sep):
        got["call"] = (name, w, v, tuple(np.round(uv_w, 1)), tuple(np.round(expect, 1)), tuple(np.round(away, 1)))
        return np.array([240.5, 250.0])

    monkeypatch.setattr(fold_column, "_search", search)
    rig, lt, rt, lr, rr, z_ref = _scene()
    out = fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref, {})
    assert out == ["right:ring/little"]
    # the ring (on the little's column, 19 px off its own; the little on its own) is the intruder, searched
    # on the left ring's line one column (20 px) across from the right little, at its height
    assert got["call"][:4] == ("ring", "left", "right", (310.0, 250.0))
    assert np.allclose(got["call"][4], (240.0, 250.0)) and np.allclose(got["call"][5], (260.0, 250.0))
    assert np.allclose(rr.points["ring"], [240.5, 250.0]) and rt.missed["ring"] == 0
    assert "little" not in rr.points and "little" not in lr.points  # the little stays unreported


def test_little_on_the_ring_moves_the_little_only_in_extra(monkeypatch):
    monkeypatch.setattr(fold_column, "_search", lambda *a, **k: np.array([260.5, 250.0]))
    rig, lt, rt, lr, rr, z_ref = _scene()
    rr.points["ring"] = (240.0, 250.0)
    rr.extra["little"] = (241.0, 244.0)  # the little on the ring's cap
    rt.filters["little"].init(np.array([241.0, 244.0]))
    state = {}
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref, state) == ["right:little/little"]
    assert np.allclose(rr.extra["little"], [260.5, 250.0]) and "little" not in rr.points
    assert np.allclose(rr.points["ring"], [240.0, 250.0])
    assert "little" not in state  # fold_cross's pairs are for reported fingers only


def test_off_or_little_not_folded_leaves_it(monkeypatch):
    monkeypatch.setattr(fold_column, "_search", lambda *a, **k: pytest.fail("no search expected"))
    rig, lt, rt, lr, rr, z_ref = _scene(little=False)
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []  # the key off
    rig, lt, rt, lr, rr, z_ref = _scene()
    rt.folded["little"] = False
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    rt.folded["little"], rt.finger_lost["little"] = True, True
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []


def test_key_default():
    assert TrackerConfig().fold_column_little is False
