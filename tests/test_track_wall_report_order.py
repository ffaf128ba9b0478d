"""A long finger's point off the hand and out of the fingers' order withheld at reporting time
(``wall_report_off_order_r``, :mod:`handmimic.vision.wall_report_order`): a constructed open hand
(a patched ``hand_mask``) and a grey wall render (never runs)."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import segment
from handmimic.vision import wall_report_order as wro
from handmimic.vision.config import TrackerConfig

PALM = np.array([300.0, 300.0])
WRIST = np.array([300.0, 380.0])
OPEN = {"thumb": (60.0, -20.0), "index": (35.0, -90.0), "middle": (5.0, -100.0),
        "ring": (-25.0, -92.0), "little": (-55.0, -70.0)}


def _mask():
    m = np.zeros((600, 600), np.uint8)
    cv2.circle(m, (300, 300), 40, 255, -1)
    for v in OPEN.values():  # five extended fingers
        cv2.line(m, (300, 300), (int(300 + v[0]), int(300 + v[1])), 255, 14)
    return m


@pytest.fixture
def mask(monkeypatch):
    m = _mask()
    monkeypatch.setattr(segment, "hand_mask", lambda image, bg, b, pol: m[b[1]:b[3], b[0]:b[2]])
    return m


def _tracker(**over):
    hand = SimpleNamespace(tips={k: PALM + np.array(v) for k, v in OPEN.items()}, palm_centre=PALM.copy(),
                           radius=8.0, palm_radius=40.0, polarity=1)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_report_off_order_r": 0.5, **over}), hand=hand,
                           bg=None, _shape=(600, 600), finger_lost={})


def _at(name, inset=6.0):
    v = np.array(OPEN[name])
    return PALM + v * (1.0 - inset / np.hypot(*v))


def test_an_index_on_the_wall_beyond_the_ring_is_withheld(mask):
    tr = _tracker()
    pos = {"thumb": _at("thumb"), "index": np.array([220.0, 215.0]),  # on the wall, the little's side of the ring
           "middle": _at("middle"), "ring": _at("ring")}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wro.drop_off_order(tr, None, pts, pos, PALM, _at("little"), WRIST) == ["index"]
    assert pts["index"] is None and all(pts[k] is not None for k in ("thumb", "middle", "ring"))


def test_kept_in_order_on_the_hand_or_put_by_another_rule(mask):
    tr = _tracker()
    base = {"thumb": _at("thumb"), "middle": _at("middle"), "ring": _at("ring")}
    # off the hand but in order (a filter just past its own finger's end): kept
    pos = {**base, "index": PALM + np.array(OPEN["index"]) * 1.25}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wro.drop_off_order(tr, None, pts, pos, PALM, _at("little"), WRIST) == []
    # out of order but on the hand (on the little's finger): not this rule's
    pos = {**base, "index": _at("little", 14.0)}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wro.drop_off_order(tr, None, pts, pos, PALM, None, WRIST) == []
    # not the filter's own point (put by wall_open_labels)
    pos = {**base, "index": np.array([220.0, 215.0])}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    pts["index"] = (221.0, 215.0)
    assert wro.drop_off_order(tr, None, pts, pos, PALM, _at("little"), WRIST) == []
    # the other points out of order among themselves (middle and ring swapped): no order to judge by
    pos = {"thumb": _at("thumb"), "index": np.array([220.0, 215.0]), "middle": _at("ring"), "ring": _at("middle")}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wro.drop_off_order(tr, None, pts, pos, PALM, None, WRIST) == []


def test_in_order_around_the_palm_but_not_the_wrist(mask):
    # the index's point on the ring's ray from the palm centre, beyond it: in order around the palm
    # centre (by a degree), out of order around the wrist (the real video's 575)
    tr = _tracker()
    ring = _at("ring")
    d = (ring - PALM) / np.hypot(*(ring - PALM))
    idx = PALM + d * 150.0 + np.array([0.8, 0.0])
    pos = {"thumb": _at("thumb"), "index": idx, "ring": ring}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wro.drop_off_order(_tracker(wall_report_off_order_wrist=False), None, dict(pts), pos, PALM,
                              _at("little"), WRIST) == []
    assert wro.drop_off_order(tr, None, pts, pos, PALM, _at("little"), WRIST) == ["index"]


def test_a_withheld_point_the_model_did_not_place_is_kept():
    pos = {"index": np.array([220.0, 215.0]), "ring": np.array([270.0, 210.0])}
    pts = {"index": (230.0, 240.0), "ring": None, "thumb": (350.0, 280.0)}  # index placed, ring not
    assert wro.keep_unplaced(pts, ["index", "ring"], {"index": (230.0, 240.0)}, pos) == ["ring"]
    assert pts["index"] == (230.0, 240.0) and pts["ring"] == (270.0, 210.0)


def test_the_key_is_on_and_checked():
    cfg = TrackerConfig()
    assert cfg.wall_report_off_order_r == 0.5 and cfg.wall_report_off_order_keep and cfg.wall_report_off_order_wrist
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"wall_report_off_order_r": -0.5})


def test_a_grey_wall_render_never_runs_it(never_on_grey_wall):
    """The stereo pipeline's frames are grey; a grey wall render never runs the saturation-wall code."""
    never_on_grey_wall([(wro, "drop_off_order")], "TIM", {"wall_report_off_order_r": 0.5})
