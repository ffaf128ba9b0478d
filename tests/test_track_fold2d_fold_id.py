"""A one-view fold's other view relabelled by the epipolar line (vision/fold_id.py, ``TrackerConfig.fold_id_r``).

A rendered M sequence (seed 18, 640x480, noise-free, the benchmark's render): the left tracker finds the
folded middle by frame 31, while the right tracker's middle filter slides up onto the open ring's tip and
pushes the right ring filter 19 px down its own finger; the ring's stereo point then ends 20 mm off (the
sequence fails on it). With the check, the right ring takes the middle's point (on the left ring's
epipolar line) and the right middle is found folded on the left fold's line. Plus the check's logic on a
synthetic rig (the partner search stubbed)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.vision import fold_cross, fold_id
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult


@pytest.fixture(scope="module")
def middle_fold(render_seq):
    return render_seq("M", 18)


def _last_ring(path, r):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    recs, _ = run_sequence_dir(path, {"tracker": {"fold_id_r": r}})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    g = truth[last["frame"]]["points"]["ring"]
    px = float(np.hypot(*(np.asarray(last["points"]["ring"]["right"]) - g["right"])))
    mm = float(np.linalg.norm(np.asarray(last["points"]["ring"]["xyz"]) - g["xyz"]))
    return px, mm


def test_fold_id_puts_the_right_ring_back_on_its_tip(middle_fold):
    px0, mm0 = _last_ring(middle_fold, 0.0)
    px1, mm1 = _last_ring(middle_fold, 0.6)
    assert px0 > 12.0 and mm0 > 15.0  # without: the right ring down its own finger
    assert px1 < 3.0 and mm1 < 8.0, (px1, mm1)


class _Hand:
    radius = 8.0
    palm_radius = 30.0  # (an open tip is > 0.85 * 4 * 30 = 102 px above the palm centre, up the image)
    directions = {k: np.array([0.0, -1.0]) for k in ("index", "middle", "ring")}


class _Tr:
    """A stand-in tracker: index/middle/ring filters, fold flags and the fields check() sets."""

    def __init__(self, pts: dict, folded: dict):
        self.cfg = TrackerConfig(fold_id_r=0.6)
        self.hand = _Hand()
        self._turn_est = 0.0
        self._reach = {k: 4.0 for k in ("index", "middle", "ring")}
        self.frame = 5
        self.folded = {k: bool(folded.get(k)) for k in ("index", "middle", "ring")}
        self.finger_lost = {k: False for k in pts}
        self.missed = {k: 3 for k in pts}
        self.spin, self._fold_seen, self._folded_at = {}, {}, {}
        self.filters = {}
        for k, uv in pts.items():
            self.filters[k] = PointKalman()
            self.filters[k].init(np.asarray(uv, float))


def _res(pts):
    res = ViewResult(0, "tracking", {k: (float(v[0]), float(v[1])) for k, v in pts.items()})
    res.extra = {"palm": (300.0, 300.0)}  # the palm centre 150 px below the open tips
    return res


def _scene(partner):
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    # the left view: the ring open at row 150, the middle folded at row 260; a 70 px disparity for both
    Lp = {"index": np.array([280.0, 140.0]), "middle": np.array([310.0, 260.0]), "ring": np.array([340.0, 150.0])}
    # the right view: its middle filter on the ring's tip (row 150), its ring filter 19 px down the ring
    Rp = {"index": np.array([210.0, 140.0]), "middle": np.array([270.0, 150.0]), "ring": np.array([271.0, 169.0])}
    z_ref = float(rig.triangulate(Lp["ring"][None], np.array([[270.0, 150.0]]))[0, 2])
    lt, rt = _Tr(Lp, {"middle": True}), _Tr(Rp, {})
    lr, rr = _res(Lp), _res(Rp)
    return rig, lt, rt, lr, rr, z_ref


def test_fold_id_relabels_the_other_view(monkeypatch):
    got = {}

    def partner(tr, image, name, rig, uv, src, dst, z_ref, tol):
        got["call"] = (name, src, dst)
        return np.array([240.0, 260.0])  # the right middle's fold on the left fold's row

    monkeypatch.setattr(fold_cross, "_partner", partner)
    rig, lt, rt, lr, rr, z_ref = _scene(True)
    assert fold_id.active(lt, rt) is False  # (no background model: the stand-in is no dark-background run)
    out = fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref)
    assert out == ["right:ring<-middle", "right:middle folded"]
    assert got["call"] == ("middle", "left", "right")
    assert np.allclose(rr.points["ring"], [270.0, 150.0]) and np.allclose(rt.filters["ring"].position, [270.0, 150.0], atol=1e-3)
    assert np.allclose(rr.points["middle"], [240.0, 260.0]) and rt.folded["middle"] and rt.missed["middle"] == 0
    assert np.allclose(rt.filters["middle"].position, [240.0, 260.0], atol=1e-3)
    # the left view is left alone
    assert np.allclose(lr.points["ring"], [340.0, 150.0]) and lt.folded["middle"]


def test_fold_id_needs_the_fold_in_the_other_view(monkeypatch):
    monkeypatch.setattr(fold_cross, "_partner", lambda *a, **k: None)
    rig, lt, rt, lr, rr, z_ref = _scene(False)
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    assert np.allclose(rr.points["ring"], [271.0, 169.0]) and not rt.folded["middle"]


def test_fold_id_distrusts_a_fold_found_just_after_a_loss(monkeypatch):
    monkeypatch.setattr(fold_cross, "_partner", lambda *a, **k: np.array([240.0, 260.0]))
    rig, lt, rt, lr, rr, z_ref = _scene(True)
    lt.frame = 3
    held = lr.points["middle"]
    lr.points["middle"] = None  # the left middle lost at frame 3 ...
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    lt.frame, lr.points["middle"] = 8, held  # ... and found folded at frame 8: not trusted
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    lt.frame = 3 + fold_id._LOST_FRAMES + 1  # long enough after: trusted
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == ["right:ring<-middle", "right:middle folded"]


def test_fold_id_needs_an_open_neighbour(monkeypatch):
    monkeypatch.setattr(fold_cross, "_partner", lambda *a, **k: np.array([240.0, 260.0]))
    rig, lt, rt, lr, rr, z_ref = _scene(True)
    lr.extra["palm"] = (340.0, 140.0)  # the left ring's point at the palm's height: folding, not open
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []


def test_fold_id_leaves_agreeing_views_alone(monkeypatch):
    monkeypatch.setattr(fold_cross, "_partner", lambda *a, **k: pytest.fail("no search expected"))
    rig, lt, rt, lr, rr, z_ref = _scene(True)
    # the right ring on its own tip (on the left ring's row): nothing to relabel
    rr.points["ring"] = (272.0, 150.5)
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    # the right middle's point off every open finger's line: nothing either
    rr.points["ring"] = (271.0, 169.0)
    rr.points["middle"] = (250.0, 215.0)
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    # on the line but far outside the hand's depth band (a 10 px disparity): nothing
    rr.points["middle"] = (330.0, 150.0)
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, z_ref) == []
    # no reference depth yet, or a view not tracking: nothing
    rr.points["middle"] = (270.0, 150.0)
    assert fold_id.check(lt, rt, lr, rr, (None, None), rig, None) == []
    lost = ViewResult(0, "lost", {})
    assert fold_id.check(lt, rt, lr, lost, (None, None), rig, z_ref) == []


def test_fold_id_key_validated():
    assert TrackerConfig().fold_id_r >= 0.0
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_id_r=-0.5)
