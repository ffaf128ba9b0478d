"""The edge-on hand's hidden thumb held and index..ring named on a thin-bump frame
(``wall_thumb_peak_hide``, :mod:`handmimic.vision.wall_thumb_hide`): the hide point from the
reported thumb's history, the key's validation and default, the all-or-nothing refusals, a grey
wall render that never runs it, and the real video's edge-on frames 558-566."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_thumb_hide as wth
from handmimic.vision.config import TrackerConfig

R = 13.0  # tip radius, px (the real video's)


def _tr(hide=12, frame=560):
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_thumb_peak_hide": hide}), frame=frame,
                           hand=SimpleNamespace(radius=R))


def _history(tr, pts, first=551):
    for i, p in enumerate(pts):
        wth.note_thumb(tr, first + i, p)


# the real video's reported thumb at 551-557: moving left smoothly, then sliding up the index
# (556: 36.6 px, 557: 33.5 px, over HIDE_STEP 1.5 tip radii = 19.5 px)
S0 = [(805.4, 252.4), (798.0, 254.8), (782.0, 257.7), (765.1, 262.8), (756.7, 265.2), (735.9, 235.2), (734.0, 201.7)]


def test_the_hide_point_is_the_last_smoothly_reached_point():
    tr = _tr()
    _history(tr, S0)
    assert np.allclose(wth.hide_point(tr, 558), S0[4])  # 555, before the slide
    # without the slide the newest point is the hide point
    tr = _tr()
    _history(tr, S0[:5])
    assert np.allclose(wth.hide_point(tr, 556), S0[4])


def test_no_hide_point_without_a_smooth_step_or_with_a_gap():
    tr = _tr()
    _history(tr, [(800.0, 250.0), (760.0, 250.0), (720.0, 250.0)])  # every step 40 px: all slides
    assert wth.hide_point(tr, 554) is None
    tr = _tr()
    _history(tr, S0[:5] + [None])  # the frame before the thin frame reported no thumb
    assert wth.hide_point(tr, 557) is None
    tr = _tr()
    _history(tr, S0[:5])
    assert wth.hide_point(tr, 560) is None  # the newest point is not the frame before


def test_the_history_is_bounded():
    tr = _tr()
    _history(tr, [(float(i), 0.0) for i in range(40)])
    assert len(tr._thumb_hist) == wth.HIDE_HISTORY + 1 and tr._thumb_hist[-1] == (551 + 39, (39.0, 0.0))


def test_refusals_leave_the_points_alone():
    pts = {"thumb": None, "index": None, "middle": None, "ring": (694.0, 195.0)}
    before = dict(pts)
    assert not wth.apply(_tr(), None, pts, (712.0, 227.0), (760.0, 300.0), 558)  # no index point
    assert pts == before
    pts["index"] = (735.0, 199.0)
    before = dict(pts)
    assert not wth.apply(_tr(hide=0), None, pts, (712.0, 227.0), (760.0, 300.0), 558)  # off
    assert not wth.apply(_tr(hide=2, frame=560), None, pts, (712.0, 227.0), (760.0, 300.0), 558)  # episode over
    assert pts == before


def test_the_keys_default_and_validation():
    assert TrackerConfig().wall_thumb_peak_hide == 12 and TrackerConfig().wall_thumb_peak_hide_follow  # on
    assert TrackerConfig.from_dict({"wall_thumb_peak_hide": 12}).wall_thumb_peak_hide == 12
    for bad in (-1, 2.5):
        with pytest.raises(HandmimicError, match="wall_thumb_peak_hide"):
            TrackerConfig.from_dict({"wall_thumb_peak_hide": bad})


def test_never_on_a_grey_wall(never_on_grey_wall):
    never_on_grey_wall([(wth, "apply"), (wth, "note_thumb")], "TIM", {"wall_thumb_peak_hide": 12})


def _fingers(width_l=16, width_r=16, gap=6):
    """A mask (uint8 0/1) of two upright fingers on a palm, their tips at y 40 and 60 (px)."""
    m = np.zeros((200, 200), np.uint8)
    m[120:, 40:160] = 1
    xl, xr = 80, 80 + width_l + gap
    m[40:121, xl:xl + width_l] = 1
    m[60:121, xr:xr + width_r] = 1
    return m, (xl + width_l / 2, 40), (xr + width_r / 2, 60)


def test_following_the_index_reaches_its_own_tip():
    m, left, right = _fingers(gap=6)  # the taller left finger inside the 20 px window, 6 px apart
    hold = np.array([right[0] + 30.0, 150.0])  # the thumb's hide point, below right of the finger
    prev = np.array([right[0], 70.0])  # the index's last point, a little below its tip
    tip = wth.follow_index(m, prev, hold, 10.0, 0.0)
    # the right finger's end along the hide point -> last point direction: on the right finger,
    # not the left one (another piece of the window's mask)
    assert tip is not None and right[0] - 8 <= tip[0] <= right[0] + 8 and 58 <= tip[1] <= 66, tip
    assert wth.follow_index(m, np.array([20.0, 20.0]), hold, 10.0, 0.0) is None  # no mask near
    # the inset moves it back toward the hide point
    t2 = wth.follow_index(m, prev, hold, 10.0, 0.6)
    assert float(np.hypot(*(t2 - hold))) < float(np.hypot(*(tip - hold)))


def test_the_real_videos_hidden_thumb(real_run):
    n = 570
    off = real_run({"wall_thumb_peak_hide": 0, "wall_thumb_peak_hide_follow": False}, n)
    on = real_run({}, n)  # the defaults: wall_thumb_peak_hide 12 with the follow
    acted = [i for i, r in enumerate(on) if r.extra.get("thumb_hidden_hold")]
    # 565 and 567: _thin_hold frames (no thin bump): the index followed from its last point
    assert acted == [558, 559, 560, 561, 562, 563, 564, 565, 566, 567], acted
    for i in (565, 567):
        assert off[i].points["index"] is None
        assert 700 < on[i].points["index"][0] < 732 and 195 < on[i].points["index"][1] < 212, on[i].points["index"]
    for i in range(n):  # only the reported points of those frames change
        for k in ("thumb", "index", "middle", "ring"):
            a, b = off[i].points.get(k), on[i].points.get(k)
            if i in acted and (k != "index" or i in (565, 567)):
                continue
            assert (a is None) == (b is None) and (a is None or np.hypot(a[0] - b[0], a[1] - b[1]) < 1e-3), (i, k)
        assert np.allclose(off[i].filters["thumb"], on[i].filters["thumb"], atol=1e-3)
    for i in acted:
        p = on[i].points
        assert off[i].points["thumb"] is None and off[i].points["middle"] is None  # lost frames without it
        # (overlays) the thumb held where it went behind the index (555: 756.7, 265.2), the middle on
        # the middle column's tip, the ring on the stacked ring and little's tip
        assert np.allclose(p["thumb"], (756.7, 265.2), atol=0.5), (i, p["thumb"])
        assert 665 < p["middle"][0] < 695 and 125 < p["middle"][1] < 150, (i, p["middle"])
        assert 620 < p["ring"][0] < 642 and 115 < p["ring"][1] < 132, (i, p["ring"])
        assert p["ring"][0] < p["middle"][0] < p["index"][0]
