"""strip_relabel (helper "wall", session 8): held fingers re-labelled by their strips' bases."""

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import strip_identity as si
from handmimic.vision import strip_relabel as sr
from handmimic.vision.config import TrackerConfig
from handmimic.vision.handinit import FIVE
from handmimic.vision.kalman import PointKalman

PALM = np.array([200.0, 260.0])
# three fingers (width 24) up from a palm disc (radius 70): index, middle, ring
BASES = {"index": (150, 215), "middle": (200, 195), "ring": (250, 215)}
TIPS = {"index": (110, 90), "middle": (200, 70), "ring": (290, 90)}


def _mask():
    m = np.zeros((400, 400), np.uint8)
    cv2.circle(m, (200, 260), 70, 255, -1)
    for k in BASES:
        cv2.line(m, BASES[k], TIPS[k], 255, 24)
    return m > 0


def _fake(pos: dict, cfg: TrackerConfig | None = None):
    """A tracker-shaped namespace: real Kalman filters at ``pos``, every finger held."""
    filters = {}
    for k in FIVE:
        kf = PointKalman(1.0, 1.0, 1.0, 1.0)
        kf.init(np.asarray(pos.get(k, (20.0 + 10 * FIVE.index(k), 20.0)), float))
        filters[k] = kf
    trk = SimpleNamespace(cfg=cfg or TrackerConfig(wall_strip_merge=True), _sat_wall=True, filters=filters,
                          hand=SimpleNamespace(radius=12.0, palm_radius=70.0),
                          finger_lost={k: False for k in FIVE}, folded={k: False for k in FIVE},
                          missed={k: FIVE.index(k) for k in FIVE}, _off_hand={k: 0 for k in FIVE},
                          dirs={k: np.array([0.0, -1.0 - FIVE.index(k)]) for k in FIVE},
                          spin={k: float(FIVE.index(k)) for k in FIVE}, _turn_est=0.0)
    m = _mask()
    trk._strip_ref = {k: (si._angle(si.trace_base(m, np.array(TIPS[k], float), PALM, 12.0, 70.0) - PALM)
                          if k in TIPS else None) for k in FIVE}
    trk._strip_ref["little"] = -10.0  # (beyond the ring; no strip drawn)
    return trk


def test_swap_and_move_hand_filter_states_over():
    trk = _fake({"index": TIPS["index"], "middle": TIPS["middle"]})
    sr._swap(trk, "index", "middle")
    assert np.allclose(trk.filters["index"].position, TIPS["middle"])
    assert np.allclose(trk.filters["middle"].position, TIPS["index"])
    assert trk.missed["index"] == 2 and trk.missed["middle"] == 1 and trk.spin["index"] == 2.0
    assert not trk.finger_lost["index"] and not trk.finger_lost["middle"]
    trk.finger_lost["ring"] = True
    sr._move(trk, "middle", "ring")  # the middle's filter (now at the index's tip) goes to the ring
    assert np.allclose(trk.filters["ring"].position, TIPS["index"])
    assert trk.finger_lost["middle"] and not trk.finger_lost["ring"] and trk.missed["ring"] == 1


def test_merge_drops_the_finger_whose_base_is_not_the_strips(monkeypatch):
    m = _mask()
    monkeypatch.setattr(si, "_mask", lambda trk, image, palm: (m, (0, 0)))
    # the index's filter slid onto the middle's tip beside the middle's own
    tip = np.array(TIPS["middle"], float)
    trk = _fake({"index": tip + 3.0, "middle": tip})
    # the tracker's rule would drop the middle (more frames without a candidate): the strip's base
    # is the middle's, so the index goes
    assert sr.merge_drop(trk, None, "index", "middle", "middle", PALM) == "index"
    both = _fake({"middle": tip, "ring": tip - 3.0})  # the ring's filter on the middle's tip
    assert sr.merge_drop(both, None, "middle", "ring", "middle", PALM) == "ring"
    # the thumb is never judged by its base; the key off keeps the tracker's choice
    assert sr.merge_drop(trk, None, "thumb", "index", "thumb", PALM) == "thumb"
    trk.cfg = TrackerConfig()
    assert sr.merge_drop(trk, None, "index", "middle", "middle", PALM) == "middle"
    # a margin no base clears: the tracker's choice
    trk.cfg = TrackerConfig(wall_strip_merge=True, wall_strip_relabel_deg=90.0)
    assert sr.merge_drop(trk, None, "index", "middle", "middle", PALM) == "middle"


def test_merge_keeps_the_choice_without_a_strip(monkeypatch):
    m = _mask()
    monkeypatch.setattr(si, "_mask", lambda trk, image, palm: (m, (0, 0)))
    trk = _fake({"index": (30.0, 30.0), "middle": (33.0, 30.0)})  # on the background: no strip
    assert sr.merge_drop(trk, None, "index", "middle", "middle", PALM) == "middle"


def test_apply_relabels_a_held_finger_on_a_lost_neighbours_strip(monkeypatch):
    m = _mask()
    monkeypatch.setattr(si, "_mask", lambda trk, image, palm: (m, (0, 0)))
    cfg = TrackerConfig(wall_strip_relabel=True, wall_strip_relabel_frames=2, wall_strip_relabel_reach=0.5)
    # the middle's filter on the ring's tip while the ring is lost; the open hand as drawn
    trk = _fake({"index": TIPS["index"], "middle": TIPS["ring"], "ring": (20.0, 20.0)}, cfg)
    trk.hand.tips = {k: np.array(TIPS.get(k, (200.0, 60.0)), float) for k in FIVE}
    trk.hand.palm_centre = PALM.copy()
    trk.finger_lost["ring"] = True
    trk.finger_lost["thumb"] = trk.finger_lost["little"] = True
    assert not sr.apply(trk, None, PALM)  # seen once: not yet
    assert sr.apply(trk, None, PALM)
    assert not trk.finger_lost["ring"] and trk.finger_lost["middle"]
    assert np.allclose(trk.filters["ring"].position, TIPS["ring"])
    assert np.allclose(trk.filters["index"].position, TIPS["index"])  # its own strip: untouched


def test_keys_off_by_default_and_checked():
    cfg = TrackerConfig()
    assert cfg.wall_strip_relabel is False and cfg.wall_strip_merge is False
    assert not sr.active(SimpleNamespace(cfg=cfg, _sat_wall=True))
    assert not sr.active(SimpleNamespace(cfg=TrackerConfig(wall_strip_relabel=True), _sat_wall=False))
    with pytest.raises(HandmimicError):
        TrackerConfig(wall_strip_relabel_frames=0)
    with pytest.raises(HandmimicError):
        TrackerConfig(wall_strip_relabel_deg=-1.0)


def test_assign_shifts_names_and_loses_the_one_left_over():
    # the shift by one: the index's filter on the middle's tip, the middle's on the ring's, the
    # ring's folded elsewhere
    trk = _fake({"index": TIPS["middle"], "middle": TIPS["ring"], "ring": (60.0, 300.0)})
    trk.folded["ring"] = True
    sr._assign(trk, {"index": "middle", "middle": "ring"})
    assert np.allclose(trk.filters["middle"].position, TIPS["middle"])
    assert np.allclose(trk.filters["ring"].position, TIPS["ring"])
    assert trk.finger_lost["index"] and not trk.finger_lost["middle"] and not trk.finger_lost["ring"]
    assert not trk.folded["ring"] and trk.missed["middle"] == 1 and trk.missed["ring"] == 2


def test_arm_angle_follows_the_forearm():
    trk = _fake({})
    m = np.zeros((600, 600), bool)
    cv2.circle(m.view(np.uint8), (300, 200), 70, 1, -1)
    for deg in (90.0, 110.0):  # the forearm straight down, then turned 20 deg
        a = np.zeros((600, 600), np.uint8)
        cv2.circle(a, (300, 200), 70, 1, -1)
        end = (int(300 + 400 * np.cos(np.radians(deg))), int(200 + 400 * np.sin(np.radians(deg))))
        cv2.line(a, (300, 200), end, 1, 60)
        got = sr._arm_angle(trk, a > 0, np.zeros(2), np.array([300.0, 200.0]), 90.0)
        assert abs(got - deg) < 3.0, (deg, got)
    # no arm within 70 deg of the wrist's side: none
    assert sr._arm_angle(trk, m, np.zeros(2), np.array([300.0, 200.0]), 90.0) is None
