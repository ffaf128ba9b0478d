"""Four extended long fingers named by the outline while the thumb lies across the palm
(``wall_open_labels_opposed_bump``, :mod:`handmimic.vision.wall_open_four`) and the little's own
reach share (``wall_open_labels_reach_little``), on drawn hands: a skin-coloured palm and finger
capsules on a grey wall, segmented by saturation as the real video is. Ground truth: the drawn
tips. A tracker stub carries the open hand's calibration (the drawn open hand's tips)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_open_four as wo4
from handmimic.vision import wall_open_labels as wol
from handmimic.vision.tracker import TrackerConfig
# the drawn hand, its tips and the tracker stub of the five-finger rule's tests
from test_track_wall_open_labels_wall import PALM, R, WRIST, _stub, _tips
from test_track_wall_open_labels_wall import _draw as _draw_open

ON = {"wall_open_labels_opposed_bump": 1.5}


def _draw(tips, skip=(), thumb_across=None):
    """The hand; ``thumb_across``: the thumb drawn from the palm's right edge to this point (px)
    over the palm instead of its extended capsule."""
    img = _draw_open(tips, skip=tuple(skip) + (("thumb",) if thumb_across is not None else ()))
    if thumb_across is not None:
        base = PALM + np.array([50.0, 25.0])
        cv2.line(img, tuple(int(x) for x in base), tuple(int(x) for x in thumb_across), (90, 130, 200), int(2 * R))
    return img


ACROSS = PALM + np.array([-10.0, -5.0])  # the opposed thumb's tip over the palm centre's left


def test_four_long_fingers_named_with_the_thumb_across_the_palm():
    tips = _tips()
    tr = _stub(tips, **ON)
    img = _draw(tips, thumb_across=ACROSS)
    assert wol.open_tips(tr, img, PALM, WRIST) is None  # four peaks: the five-finger rule says nothing
    got = wo4.opposed_tips(tr, img, PALM, WRIST, ACROSS)
    assert got is not None and list(got) == ["index", "middle", "ring", "little"]
    for k, q in got.items():
        assert np.hypot(*(q - tips[k])) < 1.5 * R, (k, q, tips[k])


def test_relabel_puts_the_shifted_long_fingers_right_and_keeps_the_thumb_out():
    tips = _tips()
    tr = _stub(tips, **ON)
    inset = tr.cfg.wall_finger_fold_inset * R
    cap = {k: t - inset * (t - PALM) / np.linalg.norm(t - PALM) for k, t in tips.items()}
    # the middle's filter on the ring's tip, the ring's on the palm (the real video's 523-525)
    shown = {"thumb": ACROSS.copy(), "index": cap["index"] + 1.0, "middle": cap["ring"] - 1.0,
             "ring": PALM + np.array([-30.0, 10.0]), "little": cap["little"]}
    got = wol.relabel(tr, _draw(tips, thumb_across=ACROSS), PALM, WRIST, shown)
    assert got is not None and set(got) == {"index", "middle", "ring"}  # the thumb keeps its own point
    assert np.allclose(got["index"], shown["index"])  # a held point near its tip is kept as it is
    assert np.allclose(got["ring"], shown["middle"])  # the middle's point was the ring's
    assert np.hypot(*(np.array(got["middle"]) - tips["middle"])) < 1.5 * R  # the free tip, from the outline
    # off: nothing
    off = _stub(tips, wall_open_labels_opposed_bump=0.0)
    assert wol.relabel(off, _draw(tips, thumb_across=ACROSS), PALM, WRIST, shown) is None


def test_an_extended_thumb_taken_for_a_long_finger_is_refused():
    # the thumb extended (a peak of its own) and the little not shown: four peaks, thumb..ring; the
    # thumb's reported point wrong, on the palm. Named index..little they would shift every label.
    tips = _tips()
    tr = _stub(tips, **ON)
    img = _draw(tips, skip=("little",))
    wrong = PALM + np.array([5.0, -10.0])
    assert wo4.opposed_tips(tr, img, PALM, WRIST, wrong) is None  # the first gap is the thumb-index one
    loose = _stub(tips, wall_open_labels_opposed_first_gap=10.0, wall_open_labels_opposed_clear=0.0, **ON)
    shifted = wo4.opposed_tips(loose, img, PALM, WRIST, wrong)
    assert shifted is not None and np.hypot(*(shifted["index"] - tips["thumb"])) < 2 * R  # (what it guards)
    # the thumb's point at a peak's tip: that peak is the thumb's
    assert wo4.opposed_tips(_stub(tips, wall_open_labels_opposed_first_gap=10.0, **ON), img, PALM, WRIST,
                            tips["thumb"]) is None


def test_a_thumb_at_the_outline_or_a_folded_finger_is_refused():
    tips = _tips()
    tr = _stub(tips, **ON)
    img = _draw(tips, thumb_across=ACROSS)
    edge = PALM + np.array([52.0, 0.0])  # on the palm's rim: not across the palm
    assert wo4.opposed_tips(tr, img, PALM, WRIST, edge) is None
    short = dict(tips)
    short["ring"] = PALM + 0.55 * (tips["ring"] - PALM)  # a half-folded ring: below the reach share
    assert wo4.opposed_tips(tr, _draw(short, thumb_across=ACROSS), PALM, WRIST, ACROSS) is None
    assert wo4.opposed_tips(tr, img, PALM, WRIST, None) is None


def test_the_little_reach_share():
    # the little stands at 0.6 of its open reach (the drawn cap's end at 0.67; the real video's 527-528: 0.72)
    tips0 = _tips()
    tips = dict(tips0)
    tips["little"] = PALM + 0.6 * (tips0["little"] - PALM)
    img = _draw(tips)
    assert wol.open_tips(_stub(tips0, wall_open_labels_reach_little=0.0), img, PALM, WRIST) is None  # 0.75 for all
    got = wol.open_tips(_stub(tips0, wall_open_labels_reach_little=0.5), img, PALM, WRIST)
    assert got is not None
    for k in wol.ORDER:
        assert np.hypot(*(got[k] - tips[k])) < 1.5 * R, k
    # the ring that short is still refused: the share is the little's only
    tips["ring"] = PALM + 0.6 * (tips0["ring"] - PALM)
    assert wol.open_tips(_stub(tips0, wall_open_labels_reach_little=0.5), _draw(tips), PALM, WRIST) is None


def test_defaults_and_validation():
    cfg = TrackerConfig()
    assert cfg.wall_open_labels_opposed_bump == 1.5  # on (session 19)
    assert cfg.wall_open_labels_reach_little == 0.6  # on (session 19)
    for bad in ({"wall_open_labels_opposed_bump": -1.0}, {"wall_open_labels_opposed_reach": 0.0},
                {"wall_open_labels_opposed_clear": -0.5}, {"wall_open_labels_opposed_first_gap": 0.0},
                {"wall_open_labels_reach_little": -0.1}):
        with pytest.raises((HandmimicError, ValueError)):
            TrackerConfig.from_dict(bad)


def test_a_grey_wall_render_never_runs_it(never_on_grey_wall):
    """The stereo pipeline's frames are grey; a grey wall render never runs the saturation-wall code."""
    never_on_grey_wall([(wo4, "opposed_tips"), (wol, "open_tips")], "TIR",
                       {"wall_open_labels_reach_little": 0.6, **ON})
