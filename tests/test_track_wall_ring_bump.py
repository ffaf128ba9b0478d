"""The ring named at its outline bump beside the stacked index-and-middle column
(``wall_ring_bump``, :mod:`handmimic.vision.wall_ring_bump`): a drawn hand mask with the ring's and
the middle's true tips, the refusals, the key's validation and default, a grey wall render that
never runs it, and the real video's frames 506-524 (the thumb across the palm)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_fold, wall_ring_bump as wrb
from handmimic.vision.config import TrackerConfig

R = 12.0  # tip radius, px
P = np.array([300.0, 420.0])  # the palm centre now and at set-up, px
# the open hand at set-up (the real video's angles around the palm centre, deg, and reaches, px)
OPEN = {"thumb": (-43.0, 157.0), "index": (-96.0, 210.0), "middle": (-114.0, 213.0), "ring": (-133.0, 207.0),
        "little": (-149.0, 197.0)}
# this frame: the index long, the middle 5 deg beside it and shorter (one piece of mask with it),
# the ring 16 deg off and curled to 135 px, the little short
NOW = {"index": (-62.0, 210.0), "middle": (-67.0, 185.0), "ring": (-78.0, 135.0), "little": (-100.0, 110.0)}


def _at(ang, dist, c=P):
    th = math.radians(ang)
    return np.array([c[0] + dist * math.cos(th), c[1] + dist * math.sin(th)])


def _mask(now=NOW):
    m = np.zeros((600, 600), np.uint8)
    cv2.circle(m, (int(P[0]), int(P[1])), 75, 1, -1)
    for ang, dist in now.values():
        a, b = _at(ang, 50.0), _at(ang, dist)
        cv2.line(m, (int(round(a[0])), int(round(a[1]))), (int(round(b[0])), int(round(b[1]))), 1, int(2 * R))
    return m


@pytest.fixture
def drawn(monkeypatch):
    """A tracker stand-in over a drawn mask (``mask`` replaces the hand mask of wall_fold's rays)."""
    state = {"mask": _mask()}

    def hand_mask(image, bg, box, polarity):
        x0, y0, x1, y1 = box
        return state["mask"][y0:y1, x0:x1] * 255

    monkeypatch.setattr(wall_fold, "hand_mask", hand_mask)
    hand = SimpleNamespace(radius=R, palm_radius=75.0, palm_centre=P.copy(), polarity=1,
                           tips={k: _at(a, d) for k, (a, d) in OPEN.items()})

    def on_hand(image, p, r):
        x, y = int(round(p[0])), int(round(p[1]))
        return bool(state["mask"][y, x])

    tr = SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_ring_bump": 0.4}), hand=hand, _shape=(600, 600),
                         bg=None, frame=None, _on_hand=on_hand)
    return tr, state


def _pts(**kw):
    pts = {"thumb": tuple(P + (0.0, -60.0)), "index": tuple(_at(NOW["index"][0], NOW["index"][1] - 0.5 * R)),
           "middle": None, "ring": None}
    pts.update(kw)
    return pts


def test_the_ring_at_its_bump_and_the_middle_on_the_columns_edge(drawn):
    tr, _ = drawn
    pts = _pts()
    assert wrb.apply(tr, None, pts, P, P + (0.0, 100.0)) == ["middle", "ring"]
    ring_tip, mid_tip = _at(*NOW["ring"]), _at(*NOW["middle"])
    assert np.linalg.norm(np.array(pts["ring"]) - ring_tip) < R, pts["ring"]
    assert np.linalg.norm(np.array(pts["middle"]) - mid_tip) < 1.5 * R, pts["middle"]
    # the middle's point on the ring's tip (or beyond it, on the little side) is re-placed too
    for wrong in (tuple(ring_tip), tuple(_at(-90.0, 100.0))):
        pts = _pts(middle=wrong, ring=tuple(_at(-120.0, 60.0)))
        assert wrb.apply(tr, None, pts, P, P + (0.0, 100.0)) == ["middle", "ring"]
        assert np.linalg.norm(np.array(pts["middle"]) - mid_tip) < 1.5 * R
    # a middle between the index and the ring keeps its point
    keep = tuple(_at(-66.0, 170.0))
    pts = _pts(middle=keep)
    assert wrb.apply(tr, None, pts, P, P + (0.0, 100.0)) == ["ring"] and pts["middle"] == keep


def test_refusals_leave_the_points_alone(drawn):
    tr, state = drawn
    wrist = P + (0.0, 100.0)
    ring_at = tuple(_at(NOW["ring"][0], NOW["ring"][1] - 0.3 * R))
    little_at = tuple(_at(NOW["little"][0], NOW["little"][1] - 0.5 * R))
    cases = [
        _pts(ring=ring_at),  # the ring already at its bump
        _pts(ring=little_at),  # the ring at the bump farther out (the little's): the first may be the middle's
        _pts(index=tuple(_at(-62.0, 150.0))),  # the index not at the column's peak
        _pts(index=None),
        # a middle between the index and the bump, 3.6 tip radii farther out than the bump: it
        # stands on its own (the noisy video's 55: the bump a blob of the middle-ring valley)
        _pts(middle=tuple(_at(-70.0, 190.0))),
    ]
    for pts in cases:
        before = dict(pts)
        assert wrb.apply(tr, None, pts, P, wrist) == [] and pts == before
    # a ring measured this frame on the hand mask is the tracker's own evidence
    pts = _pts(ring=tuple(_at(-80.0, 100.0)))
    before = dict(pts)
    assert wrb.apply(tr, None, pts, P, wrist, {"ring": True}) == [] and pts == before
    assert wrb.apply(tr, None, dict(before), P, wrist, {"ring": False}) == ["middle", "ring"]
    # the middle standing on its own (as long as the index, 18 deg off): no stacked column
    state["mask"] = _mask({**NOW, "middle": (-80.0, 200.0), "ring": (-95.0, 135.0), "little": (-115.0, 110.0)})
    pts = _pts()
    assert wrb.apply(tr, None, pts, P, wrist) == [] and pts["ring"] is None


def test_the_key_default_and_validation():
    assert TrackerConfig().wall_ring_bump == 0.4  # on (colour walls only)
    assert TrackerConfig.from_dict({"wall_ring_bump": 0.4}).wall_ring_bump == 0.4
    with pytest.raises(HandmimicError, match="wall_ring_bump"):
        TrackerConfig.from_dict({"wall_ring_bump": -0.1})


def test_never_on_a_grey_wall(never_on_grey_wall):
    never_on_grey_wall([(wrb, "apply"), (wrb, "find_bump")], "IMR", {"wall_ring_bump": 0.4})


TIPS = ("thumb", "index", "middle", "ring")


def test_the_real_videos_ring_beside_the_stacked_column(real_run):
    """Frames 506-524: the index and middle one mask piece, the thumb across the palm. Without the
    key 509, 512, 513, 517, 518, 523, 524 are lost and the middle / ring sit on the ring's tip, the
    wall or the thumb; with it all four are reported on 506-524, the ring on its own tip and the
    middle beside the index (overlays), and nothing else changes."""
    n = 527
    off = real_run({"wall_ring_bump": 0.0}, n)
    on = real_run({"wall_ring_bump": 0.4}, n)
    changed = set()
    for i, (a, b) in enumerate(zip(off, on)):
        assert a.state == b.state and a.filters == b.filters, i  # only the reported points change
        for k in TIPS:
            pa, pb = a.points.get(k), b.points.get(k)
            if (pa is None) != (pb is None) or (pa is not None and np.hypot(pa[0] - pb[0], pa[1] - pb[1]) > 1e-3):
                changed.add(i)
    assert changed and min(changed) >= 505 and max(changed) <= 525, sorted(changed)
    assert sum(all(off[i].points.get(k) is not None for k in TIPS) for i in range(506, 525)) <= 13
    for i in range(506, 525):
        p = on[i].points
        assert all(p.get(k) is not None for k in TIPS), i
        # (overlays) the ring's tip at x 760-820, y 170-195; the middle's on the column's ring-side
        # edge above it; the order ring < middle < index left to right
        assert 750 < p["ring"][0] < 825 and 168 < p["ring"][1] < 198, (i, p["ring"])
        assert p["ring"][0] < p["middle"][0] < p["index"][0] and p["middle"][1] < p["ring"][1], (i, p)
    for i in (514, 515, 516, 519, 520):  # the ring was on the thumb's tip, the middle on the thumb
        assert np.hypot(*(np.array(on[i].points["ring"]) - on[i].points["thumb"])) > 3 * on[i].radius, i
