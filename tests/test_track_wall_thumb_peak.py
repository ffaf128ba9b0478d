"""The thumb reported at the outline's outermost bump on the thumb's side (``wall_thumb_peak``,
:mod:`handmimic.vision.wall_thumb_peak`): a constructed edge-on hand (a palm disc, the stacked
long fingers as one tall bar, the thumb as a shorter bar on the thumb's side; the hand mask
given by a patched ``hand_mask``), and the real video's edge-on hand (frames 550-580: the
thumb's filter on the stacked fingers, the thumb reported at its own bump with the key on, the
tracker's own path the same either way)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.vision import wall_fold
from handmimic.vision import wall_thumb_peak as wtp
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS

PALM = np.array([300.0, 300.0])
WRIST = np.array([300.0, 380.0])
# an open right hand, palm toward the camera (image coordinates, y down): the thumb on the right
OPEN = {"thumb": (60.0, -20.0), "index": (35.0, -90.0), "middle": (5.0, -100.0),
        "ring": (-25.0, -92.0), "little": (-55.0, -70.0)}
THUMB_DIR = -30.0  # deg, image angle of the constructed thumb (up and to the right)


def _mask(thumb_len=75.0, stack_len=110.0):
    m = np.zeros((600, 600), np.uint8)
    cv2.circle(m, (300, 300), 40, 255, -1)
    cv2.line(m, (300, 300), (300, int(300 - stack_len)), 255, 20)  # index..little stacked edge-on
    a = math.radians(THUMB_DIR)
    end = (int(round(300 + thumb_len * math.cos(a))), int(round(300 + thumb_len * math.sin(a))))
    if thumb_len > 0:
        cv2.line(m, (300, 300), end, 255, 14)
    return m


@pytest.fixture
def mask(monkeypatch):
    box = {"m": _mask()}
    monkeypatch.setattr(wall_fold, "hand_mask",
                        lambda image, bg, b, pol: box["m"][b[1]:b[3], b[0]:b[2]])
    return box


def _tracker(**over):
    hand = SimpleNamespace(tips={k: PALM + np.array(v) for k, v in OPEN.items()}, palm_centre=PALM.copy(),
                           radius=8.0, palm_radius=40.0, polarity=1)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_thumb_peak": True, **over}), hand=hand,
                           bg=None, _shape=(600, 600))


def _thumb_end(length=75.0):
    a = math.radians(THUMB_DIR)
    return PALM + length * np.array([math.cos(a), math.sin(a)])


def test_the_thumb_on_the_stacked_fingers_is_reported_at_its_own_bump(mask):
    shown = {"thumb": np.array([300.0, 205.0]), "ring": np.array([302.0, 200.0])}  # both on the stack
    got = wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown)
    assert got is not None
    assert np.hypot(*(np.array(got) - _thumb_end())) < 1.5 * 8.0  # near the thumb bar's end, inset


def test_a_thumb_already_on_its_bump_is_left_alone(mask):
    shown = {"thumb": _thumb_end(70.0), "ring": np.array([302.0, 200.0])}
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is None


def test_a_reported_finger_at_the_bump_refuses(mask):
    # the thumb across the palm in opposition: the outermost bump on the thumb's side is the index's,
    # and the index's own point is reported there
    shown = {"thumb": np.array([300.0, 205.0]), "index": _thumb_end(70.0)}
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is None
    # a finger a few degrees short of the bump is within the margin: refused too
    a = math.radians(THUMB_DIR - 6.0)
    shown["index"] = PALM + 70.0 * np.array([math.cos(a), math.sin(a)])
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is None
    assert wtp.thumb_peak(_tracker(wall_thumb_peak_margin=3.0), None, PALM, WRIST, shown) is not None


def test_a_bump_as_tall_as_the_stack_or_no_second_bump_refuses(mask, monkeypatch):
    monkeypatch.setattr(wtp, "CLIMB_REACH", 3.0)  # (the climb's own limit: the next test)
    shown = {"thumb": np.array([300.0, 205.0]), "ring": np.array([302.0, 200.0])}
    mask["m"] = _mask(thumb_len=100.0)  # nearly as tall as the stack: a long finger, not the thumb
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is None
    assert wtp.thumb_peak(_tracker(wall_thumb_peak_ratio=1.0), None, PALM, WRIST, shown) is not None
    mask["m"] = _mask(thumb_len=0.0)  # one bump only
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is None


def test_wall_thumb_peak_is_on_by_default():
    assert TrackerConfig().wall_thumb_peak


def _run(real_run, on):
    """Per frame of the real video's 0-580 (the hand edge-on at 550-580): the state, the reported
    points, the filters' positions, thumb_peak."""
    # (wall_thumb_peak_low_r off: its acts, from a moved palm centre, are tests/test_track_wall_report.py's;
    # wall_thumb_peak_thin off: tests/test_track_wall_thumb_thin.py's; wall_thumb_peak_far_r off, which
    # moves the thumb's filter: tests/test_track_wall_thumb_far.py's)
    return [(r.state, r.points, r.filters, bool(r.extra.get("thumb_peak")))
            for r in real_run({"wall_thumb_peak": on, "wall_thumb_peak_low_r": 0.0, "wall_thumb_peak_thin": 0.0,
                               "wall_thumb_peak_far_r": 0.0})]


def test_the_edge_on_hands_thumb_is_reported_on_its_own_bump(real_run):
    off, on = _run(real_run, False), _run(real_run, True)
    assert [o[2] for o in off] == [o[2] for o in on]  # the filters' own path is the same
    acted = [i for i in range(556, 581) if on[i][3]]
    assert len(acted) >= 5  # frames 558-562, 575-577 at the time of writing
    for i in acted:
        pts = on[i][1]
        t = np.array(pts["thumb"])
        assert np.hypot(*(t - np.array(off[i][1]["thumb"]))) > 12.0  # moved off the stacked fingers
        # the rule's point is the bump right of every other reported tip. At 575-577 that is the
        # thumb's own; session 20's overlays show that at 556-566 the bump is the INDEX, come down in
        # front of the thumb (1.5-1.8 tip radii wide against the thumb's 1.8-3.1), so there the rule
        # reports the thumb on the index's tip: wrong, and counted as tracked.
        # `wall_thumb_peak_thin` (on by default, off here) withholds it there.
        others = [np.array(p) for k, p in pts.items() if k in TIPS and k != "thumb" and p is not None]
        assert all(t[0] > p[0] for p in others)


def test_grey_frames_never_reach_the_saturation_wall_code():
    """The key acts only where ``_sat_wall`` (a colour wall segmented by saturation); the stereo
    pipeline's frames (every synthetic render) are grey, which ``classify_background`` never
    segments by saturation."""
    from handmimic.vision.segment import classify_background

    colour = np.full((120, 160, 3), (150, 150, 152), np.uint8)  # a grey-ish wall, colour frame
    colour[40:80, 60:100] = (120, 150, 200)  # a skin patch
    assert classify_background(colour, "wall", "sat").skin == "sat"
    grey = cv2.cvtColor(colour, cv2.COLOR_BGR2GRAY)
    assert classify_background(grey, "wall", "sat").skin != "sat"


def test_a_climb_down_the_forearm_refuses(mask):
    # a bump whose climb ends beyond 1.5 of the thumb's open reach (63 px here) is no thumb's tip
    shown = {"thumb": np.array([300.0, 205.0]), "ring": np.array([302.0, 200.0])}
    mask["m"] = _mask(thumb_len=100.0, stack_len=140.0)
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is None
    mask["m"] = _mask(thumb_len=85.0, stack_len=140.0)
    assert wtp.thumb_peak(_tracker(), None, PALM, WRIST, shown) is not None
