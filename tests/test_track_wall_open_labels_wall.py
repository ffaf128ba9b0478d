"""An open hand's five fingertips labelled by their order at reporting time (``wall_open_labels``,
:mod:`handmimic.vision.wall_open_labels`), on drawn hands: a skin-coloured palm and five finger
capsules on a grey wall, segmented by saturation as the real video is. Ground truth: the drawn
tips. A tracker stub carries the open hand's calibration (the drawn tips themselves)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_open_labels as wol
from handmimic.vision.segment import Background
from handmimic.vision.tracker import TrackerConfig

H, W = 480, 640
R = 10.0  # tip radius, px
PALM = np.array([320.0, 300.0])
WRIST = np.array([320.0, 390.0])
# a right hand, palm toward the camera: the thumb on the image's right, fingers up
ANGLES = {"thumb": -20.0, "index": -65.0, "middle": -88.0, "ring": -110.0, "little": -132.0}  # deg, image
REACH = {"thumb": 120.0, "index": 165.0, "middle": 175.0, "ring": 165.0, "little": 140.0}  # px from PALM


def _tips(angles=ANGLES, reach=REACH, turn=0.0, centre=PALM):
    return {k: centre + reach[k] * np.array([math.cos(math.radians(a + turn)), math.sin(math.radians(a + turn))])
            for k, a in angles.items()}


def _draw(tips, centre=PALM, skip=()):
    img = np.full((H, W, 3), 128, np.uint8)
    skin = (90, 130, 200)  # BGR
    cv2.circle(img, tuple(int(round(x)) for x in centre), 55, skin, -1)
    for k, t in tips.items():
        if k in skip:
            continue
        cv2.line(img, tuple(int(round(x)) for x in centre), tuple(int(round(x)) for x in t), skin, int(2 * R))
        cv2.circle(img, tuple(int(round(x)) for x in t), int(R), skin, -1)
    return img


def _stub(tips0, **cfg):
    hand = SimpleNamespace(tips=tips0, palm_centre=PALM.copy(), radius=R, palm_radius=50.0, polarity=1)
    bg = Background(kind="wall", threshold=10.0, chroma=(128.0, 128.0), skin="sat", sat0=0.0, sat_threshold=40.0)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_open_labels": True, **cfg}), hand=hand, bg=bg,
                           _shape=(H, W))


def test_five_tips_found_in_order():
    tips = _tips()
    tr = _stub(tips)
    got = wol.open_tips(tr, _draw(tips), PALM, WRIST)
    assert got is not None and list(got) == list(wol.ORDER)
    for k in wol.ORDER:
        # the tip's cap centre: inside the drawn outline, within a tip radius or so of its end
        assert np.hypot(*(got[k] - tips[k])) < 1.5 * R, (k, got[k], tips[k])


def test_turned_hand_and_slanted_finger():
    # the hand turned 25 deg in the image and the ring bent sideways (its ray from the palm
    # centre leaves the finger's side): the climb still ends at the ring's tip
    tips0 = _tips()
    tips = _tips(turn=25.0)
    bend = tips["ring"] + np.array([-18.0, 6.0])
    tips["ring"] = bend
    wrist = PALM + (WRIST - PALM) @ np.array([[math.cos(math.radians(25)), math.sin(math.radians(25))],
                                              [-math.sin(math.radians(25)), math.cos(math.radians(25))]])
    got = wol.open_tips(_stub(tips0), _draw(tips), PALM, wrist)
    assert got is not None
    for k in wol.ORDER:
        assert np.hypot(*(got[k] - tips[k])) < 1.5 * R, (k, got[k], tips[k])


def test_shifted_labels_are_put_right():
    # the pinch's shift by one: the index's filter on the middle's tip, the middle's on the
    # ring's, the ring's on the little's; the index's own tip unlabelled
    tips = _tips()
    tr = _stub(tips)
    inset = tr.cfg.wall_finger_fold_inset * R
    cap = {k: t - inset * (t - PALM) / np.linalg.norm(t - PALM) for k, t in tips.items()}
    shown = {"thumb": cap["thumb"] + 2.0, "index": cap["middle"] + 1.0, "middle": cap["ring"] - 1.0,
             "ring": cap["little"], "little": cap["little"] + 0.5}
    got = wol.relabel(tr, _draw(tips), PALM, WRIST, shown)
    assert got is not None
    assert np.allclose(got["thumb"], shown["thumb"])  # a held point near its tip is kept as it is
    assert np.allclose(got["middle"], shown["index"])  # the points change hands
    assert np.allclose(got["ring"], shown["middle"])
    assert np.hypot(*(np.array(got["index"]) - tips["index"])) < 1.5 * R  # the free tip, from the outline


def test_no_relabel_without_five_extended_tips():
    tips = _tips()
    tr = _stub(tips)
    assert wol.open_tips(tr, _draw(tips, skip=("middle",)), PALM, WRIST) is None  # four fingers shown
    short = dict(tips)
    short["ring"] = PALM + 0.55 * (tips["ring"] - PALM)  # a half-folded ring: below the reach share
    assert wol.open_tips(tr, _draw(short), PALM, WRIST) is None
    assert wol.relabel(tr, _draw(short), PALM, WRIST, {"thumb": tips["thumb"]}) is None
    assert wol.open_tips(tr, np.full((H, W, 3), 128, np.uint8), PALM, WRIST) is None  # no hand


def test_mirrored_hand():
    # the other chirality (a left hand, or the back toward the camera): the thumb on the left
    mirror = {k: 180.0 - a for k, a in ANGLES.items()}
    tips = _tips(angles=mirror)
    got = wol.open_tips(_stub(tips), _draw(tips), PALM, WRIST)
    assert got is not None
    for k in wol.ORDER:
        assert np.hypot(*(got[k] - tips[k])) < 1.5 * R, k


def test_on_by_default_and_validated():
    assert TrackerConfig().wall_open_labels
    for bad in ({"wall_open_labels_span": 0.0}, {"wall_open_labels_span": 200.0}, {"wall_open_labels_bump": -1.0},
                {"wall_open_labels_reach": 0.0}, {"wall_open_labels_near": -0.5}, {"wall_open_labels_gap": -1.0}):
        with pytest.raises((HandmimicError, ValueError)):
            TrackerConfig.from_dict(bad)


def test_real_video_shift_by_one_relabelled(real_run):
    """Real video frames 338-343: the open hand after the pinch, all fingers extended (3-D
    truth: wrist-to-tip 0.98-1.16 of frame 0's), the index's filter on the middle's tip, the
    middle's on the ring's (stills). With the key on, the thumb..ring points are reported in
    the thumb-to-little order around the wrist while the filters are not: the index is reported
    at the free tip and the middle at the index filter's point. (The hook writes the reported
    points only; the filters are the tracker's own.)"""
    from handmimic.vision.tracker import TIPS


    def ordered(p):
        w = np.array(p["wrist"])
        a = [math.degrees(math.atan2(p[k][1] - w[1], p[k][0] - w[0])) for k in TIPS[:4]]
        return all(x > y for x, y in zip(a[:-1], a[1:]))  # the thumb on the right: angles fall

    fixed = 0
    for i, res in enumerate(real_run({"wall_open_labels": True}, 344)):
        if i < 338:
            continue
        assert res.state == "tracking"
        held = {k: res.filters[k] for k in TIPS}
        held["wrist"] = res.points["wrist"]
        p = res.points
        if all(p[k] is not None for k in TIPS[:4]) and ordered(p) and not ordered(held):
            assert np.allclose(p["middle"], held["index"], atol=1e-6)  # the points changed hands
            assert np.hypot(*(np.array(p["index"]) - held["index"])) > 3 * res.radius
            fixed += 1
    assert fixed >= 5
