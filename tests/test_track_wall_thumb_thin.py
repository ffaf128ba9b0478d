"""A thumb's bump as thin as a long finger is the index covering the thumb (``wall_thumb_peak_thin``,
:func:`handmimic.vision.wall_thumb_peak.thin_to_index`): a constructed hand mask (a palm disc, bars
of a known width; the hand mask given by a patched ``hand_mask``), the key's validation, and a grey
wall render that never runs it."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import segment, wall_fold
from handmimic.vision import wall_thumb_peak as wtp
from handmimic.vision.config import TrackerConfig

R = 8.0  # tip radius, px
TIP = np.array([300.0, 130.0])  # the bar's reported end: 0.6 tip radii inside the outline's end


def _mask(width: int) -> np.ndarray:
    m = np.zeros((400, 600), np.uint8)
    cv2.circle(m, (300, 300), 40, 255, -1)
    cv2.line(m, (300, 300), (300, 125), 255, width)  # one finger (or thumb) up from the palm
    return m


@pytest.fixture
def mask(monkeypatch):
    box = {"m": _mask(12)}  # 13 px across: 1.6 tip radii, a long finger's

    def hm(image, bg, b, pol):
        return box["m"][b[1]:b[3], b[0]:b[2]]

    monkeypatch.setattr(segment, "hand_mask", hm)
    monkeypatch.setattr(wall_fold, "hand_mask", hm)
    return box


def _tracker(**over):
    hand = SimpleNamespace(radius=R, polarity=1)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_thumb_peak_thin": 1.7, **over}), hand=hand,
                           bg=None, _shape=(400, 600))


@pytest.mark.parametrize("width", [12, 14, 20, 26])
def test_bump_width_is_the_bars_width_in_tip_radii(mask, width):
    mask["m"] = _mask(width)
    got = wtp.bump_width(_tracker(), None, TIP)
    # cv2.line's bar of thickness w is w + 1 px across; the 3x3 distance transform is within a pixel
    assert abs(got * R - (width + 1)) <= 2.0, (width, got * R)


def test_a_thin_bump_reports_the_index_there_and_withholds_the_thumb(mask):
    pts = {"thumb": (300.0, 130.0), "index": None, "middle": (250.0, 150.0), "ring": None}
    assert wtp.thin_to_index(_tracker(), None, pts, TIP)
    assert pts["thumb"] is None and pts["index"] == (300.0, 130.0)
    assert pts["middle"] == (250.0, 150.0) and pts["ring"] is None  # the others untouched


def test_an_index_on_the_hand_keeps_its_point_one_off_the_hand_is_moved(mask):
    pts = {"thumb": (300.0, 130.0), "index": (300.0, 250.0)}  # on the palm disc
    assert wtp.thin_to_index(_tracker(), None, pts, TIP)
    assert pts["thumb"] is None and pts["index"] == (300.0, 250.0)
    pts = {"thumb": (300.0, 130.0), "index": (450.0, 100.0)}  # on the wall
    assert wtp.thin_to_index(_tracker(), None, pts, TIP)
    assert pts["index"] == (300.0, 130.0)


def test_a_thumb_wide_bump_is_left_alone(mask):
    mask["m"] = _mask(24)  # 3 tip radii: a thumb
    pts = {"thumb": (300.0, 130.0), "index": None}
    assert not wtp.thin_to_index(_tracker(), None, pts, TIP)
    assert pts == {"thumb": (300.0, 130.0), "index": None}
    # the threshold decides: a wider one calls the same bar thin
    assert wtp.thin_to_index(_tracker(wall_thumb_peak_thin=3.5), None, pts, TIP)
    assert pts["thumb"] is None


def test_the_key_is_on_by_default_and_validated():
    assert TrackerConfig().wall_thumb_peak_thin == 1.7
    with pytest.raises(HandmimicError, match="wall_thumb_peak_thin"):
        TrackerConfig.from_dict({"wall_thumb_peak_thin": -1.0})
    assert TrackerConfig().wall_thumb_peak_thin_hold == 2
    for bad in (-1, 1.5):
        with pytest.raises(HandmimicError, match="wall_thumb_peak_thin_hold"):
            TrackerConfig.from_dict({"wall_thumb_peak_thin_hold": bad})


def test_never_on_a_grey_wall(never_on_grey_wall):
    never_on_grey_wall([(wtp, "thin_to_index"), (wtp, "bump_width")], "TIM", {"wall_thumb_peak_thin": 1.7})

