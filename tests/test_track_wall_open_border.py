"""An open hand whose palm centre lies at the image's border is not taken on a colour wall
(``TrackerConfig.wall_open_border_r``, :func:`handmimic.vision.handinit.on_border`): the real
video's dark door frame at its left edge passes the saturation mask, and with noise the open-hand
check took it for a hand (palm centre at x = 0). Drawn hands: a skin-coloured palm, forearm and
five finger capsules on a grey wall; ground truth: the drawn palm centre."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.handinit import find_open_hand, on_border
from handmimic.vision.segment import classify_background
from handmimic.vision.tracker import TrackerConfig

H, W = 480, 640
ANGLES = {"thumb": -20.0, "index": -65.0, "middle": -88.0, "ring": -110.0, "little": -132.0}  # deg, image
REACH = {"thumb": 120.0, "index": 165.0, "middle": 175.0, "ring": 165.0, "little": 140.0}  # px


def _draw(centre, turn, skin=(90, 130, 200), wall=128):
    img = np.full((H, W, 3), wall, np.uint8)
    c = tuple(int(round(x)) for x in centre)
    cv2.circle(img, c, 55, skin, -1)
    wr = np.array(centre) + 90 * np.array([math.cos(math.radians(90 + turn)), math.sin(math.radians(90 + turn))])
    cv2.line(img, c, tuple(int(x) for x in wr), skin, 80)
    for k, a in ANGLES.items():
        t = np.array(centre) + REACH[k] * np.array([math.cos(math.radians(a + turn)), math.sin(math.radians(a + turn))])
        cv2.line(img, c, tuple(int(round(x)) for x in t), skin, 20)
        cv2.circle(img, tuple(int(round(x)) for x in t), 10, skin, -1)
    return img


def _find(img, r):
    bg = classify_background(img, "auto", "sat")
    assert bg.skin == "sat"
    return find_open_hand(img, bg, TrackerConfig.from_dict({"method": "refined", "wall_open_border_r": r}))


@pytest.mark.parametrize("x", [30, 45])
def test_palm_at_the_border_is_refused(x):
    # fingers pointing right, the palm's centre 30-45 px from the left edge (palm radius ~55)
    img = _draw((x, 240), 90)
    off = _find(img, 0.0)
    assert off is not None and abs(off.palm_centre[0] - x) < 5  # found with the key off
    assert _find(img, 1.0) is None


@pytest.mark.parametrize("centre,turn", [((320, 300), 0), ((70, 240), 90)])
def test_palm_clear_of_the_border_is_kept(centre, turn):
    h = _find(_draw(centre, turn), 1.0)
    assert h is not None and np.hypot(*(h.palm_centre - np.array(centre))) < 5


def test_the_next_component_is_taken():
    # a bigger skin blob at the left edge (the door frame) beside the real hand: the hand is found
    img = _draw((400, 300), 0)
    img[:, :60] = (60, 90, 160)
    h = _find(img, 1.0)
    assert h is not None and np.hypot(*(h.palm_centre - np.array([400, 300]))) < 5


def test_grey_frames_and_paper_method_never_refuse():
    img = _draw((30, 240), 90)
    bg = classify_background(img, "auto", "sat")
    hand = _find(img, 0.0)
    assert on_border(hand, img, bg, TrackerConfig.from_dict({"method": "refined"}))
    assert not on_border(hand, img, bg, TrackerConfig.from_dict({"method": "paper"}))
    grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    gbg = classify_background(grey, "auto", "sat")
    assert not on_border(hand, grey, gbg, TrackerConfig.from_dict({"method": "refined"}))


def test_config_is_validated():
    with pytest.raises(HandmimicError, match="wall_open_border_r"):
        TrackerConfig.from_dict({"wall_open_border_r": -1.0})
