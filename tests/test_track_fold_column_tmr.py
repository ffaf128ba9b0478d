"""Two folded neighbours on one column in one view (vision/fold_column.py, ``TrackerConfig.fold_column_r``).

A rendered TMR sequence (seed 13, 640x480, noise-free, the benchmark's render): from frame ~40 the right
tracker's folded ring sits on the folded middle's middle phalanx (20.7 px off its tip on the last frame,
both points on the middle's column); with the check it is moved one column across, onto the dark end on
the left ring's epipolar line. Plus the check's logic on a synthetic rig (the end search stubbed)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.vision import fold_column
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult

LONG = ("index", "middle", "ring")


@pytest.fixture(scope="module")
def tmr13(render_seq):
    return render_seq("TMR", 13)


def _last_right_ring(path, r):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    recs, _ = run_sequence_dir(path, {"tracker": {"fold_column_r": r}})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    g = truth[last["frame"]]["points"]["ring"]["right"]
    return float(np.hypot(*(np.asarray(last["points"]["ring"]["right"]) - g)))


def test_fold_column_moves_the_right_ring_to_its_column(tmr13):
    px0 = _last_right_ring(tmr13, 0.0)
    px1 = _last_right_ring(tmr13, 1.0)
    assert px0 > 12.0  # without: on the middle's column
    assert px1 < 6.0, px1


class _Hand:
    radius = 8.0
    palm_radius = 30.0
    palm_centre = np.array([300.0, 300.0])
    # open tips 150 px above the palm centre, 20 px apart; the axes straight up the image
    tips = {"index": np.array([270.0, 150.0]), "middle": np.array([290.0, 140.0]),
            "ring": np.array([310.0, 150.0])}
    directions = {k: np.array([0.0, -1.0]) for k in LONG}


class _Tr:
    """A stand-in tracker: the fields check() reads and sets."""

    def __init__(self, pts: dict, folded: dict):
        self.cfg = TrackerConfig(fold_column_r=1.0)
        self.hand = _Hand()
        self._turn_est = 0.0
        self.frame = 5
        self.folded = {k: bool(folded.get(k)) for k in LONG}
        self.finger_lost = {k: False for k in pts}
        self.missed = {k: 3 for k in pts}
        self.spin, self._fold_seen, self._folded_at = {}, {}, {}
        self.filters = {}
        for k, uv in pts.items():
            self.filters[k] = PointKalman()
            self.filters[k].init(np.asarray(uv, float))


def _res(pts):
    res = ViewResult(0, "tracking", {k: (float(v[0]), float(v[1])) for k, v in pts.items()})
    res.extra = {"palm": (300.0, 300.0)}
    return res


def _scene():
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    # the left view: the middle and ring folded on their own columns (x 290, 310) at row 250
    Lp = {"index": np.array([270.0, 150.0]), "middle": np.array([290.0, 250.0]), "ring": np.array([310.0, 250.0])}
    # the right view (70 px disparity): the middle on its column; the ring on the middle's column, higher up
    Rp = {"index": np.array([200.0, 150.0]), "middle": np.array([220.0, 250.0]), "ring": np.array([222.0, 238.0])}
    z_ref = float(rig.triangulate(Lp["ring"][None], np.array([[240.0, 250.0]]))[0, 2])
    lt, rt = _Tr(Lp, {"middle": True, "ring": True}), _Tr(Rp, {"middle": True, "ring": True})
    return rig, lt, rt, _res(Lp), _res(Rp), z_ref


def test_fold_column_moves_the_intruder(monkeypatch):
    got = {}

    def search(tr, image, name, rig, uv_w, w, v, expect, n, z_ref, tol, away, min_sep):
        got["call"] = (name, w, v, tuple(np.round(uv_w, 1)), tuple(np.round(expect, 1)), tuple(np.round(away, 1)))
        return np.array([240.5, 250.0])  # the right ring's own dark end, on the left ring's row

    monkeypatch.setattr(fold_column, "_search", search)
    rig, lt, rt, lr, rr, z_ref = _scene()
    assert fold_column.active(lt, rt) is False  # (no background model: the stand-in is no dark-background run)
    state = {"ring": (np.array([310.0, 250.0]), np.array([222.0, 238.0])), "_pending": {"ring": {"right": 1}}}
    out = fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref, state)
    assert out == ["right:ring"]
    # the ring (8 px off its own column, the middle 2) is the intruder; searched on the left ring's line,
    # one column (20 px) across from the right middle, at its height
    assert got["call"][:4] == ("ring", "left", "right", (310.0, 250.0))
    assert np.allclose(got["call"][4], (240.0, 250.0)) and np.allclose(got["call"][5], (220.0, 250.0))
    assert np.allclose(rr.points["ring"], [240.5, 250.0]) and rt.folded["ring"] and rt.missed["ring"] == 0
    assert np.allclose(rt.filters["ring"].position, [240.5, 250.0], atol=1e-3)
    # fold_cross's agreed pair is the new one (else hold would put the move back next frame)
    assert np.allclose(state["ring"][0], [310.0, 250.0]) and np.allclose(state["ring"][1], [240.5, 250.0])
    assert "ring" not in state["_pending"]
    # the left view and the right middle are left alone
    assert np.allclose(lr.points["ring"], [310.0, 250.0]) and np.allclose(rr.points["middle"], [220.0, 250.0])


def test_fold_column_needs_an_end_to_move_to(monkeypatch):
    monkeypatch.setattr(fold_column, "_search", lambda *a, **k: None)
    rig, lt, rt, lr, rr, z_ref = _scene()
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    assert np.allclose(rr.points["ring"], [222.0, 238.0])


def test_fold_column_leaves_two_columns_alone(monkeypatch):
    monkeypatch.setattr(fold_column, "_search", lambda *a, **k: pytest.fail("no search expected"))
    rig, lt, rt, lr, rr, z_ref = _scene()
    rr.points["ring"] = (240.0, 250.0)  # on its own column
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    rr.points["ring"] = (222.0, 238.0)
    rt.folded["ring"] = False  # one of the two not folded in that view: nothing
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    rt.folded["ring"] = True
    # no reference depth yet, or a view not tracking: nothing
    assert fold_column.check(lt, rt, lr, rr, (None, None), rig, None) == []
    assert fold_column.check(lt, rt, lr, ViewResult(0, "lost", {}), (None, None), rig, z_ref) == []


def test_fold_column_key_validated():
    assert TrackerConfig().fold_column_r == 1.0  # on by default
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_column_r=-1.0)
