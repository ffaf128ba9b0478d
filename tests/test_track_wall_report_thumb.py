"""A long finger's point on the opposed thumb's withheld (``wall_report_on_thumb_r``) and the model's
places beyond the opposed thumb refused (``wall_model_place_opposed_side``),
:mod:`handmimic.vision.wall_report_thumb`: constructed points, a grey wall render (never runs) and
the real video's opposed thumb (frames 505-525)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_report_thumb as wrt
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS

PALM = np.array([300.0, 300.0])
WRIST = np.array([300.0, 380.0])
# the open hand (image, y down): thumb to the right, index..little from right to left
OPEN = {"thumb": (60.0, -20.0), "index": (35.0, -90.0), "middle": (5.0, -100.0),
        "ring": (-25.0, -92.0), "little": (-55.0, -70.0)}


def _tracker(r=2.0):
    hand = SimpleNamespace(tips={k: PALM + np.array(v) for k, v in OPEN.items()}, palm_centre=PALM.copy(),
                           radius=8.0, palm_radius=40.0)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_report_on_thumb_r": r}), hand=hand,
                           _on_hand=lambda image, p, rr: True)


def test_a_long_finger_on_the_opposed_thumb_is_withheld():
    # the thumb across the palm (its tip left of the middle's base), the middle's point 12 px from it
    pts = {"thumb": (285.0, 250.0), "index": (335.0, 210.0), "middle": (290.0, 239.0), "ring": None}
    little = np.array([245.0, 230.0])
    out = wrt.drop_on_thumb(_tracker(), None, pts, PALM, WRIST, little)
    assert out == {"middle": (290.0, 239.0)} and pts["middle"] is None and pts["thumb"] == (285.0, 250.0)
    pts["middle"] = (290.0, 239.0)  # 12 px = 1.5 radii: a radius of 1.0 leaves it
    assert wrt.drop_on_thumb(_tracker(1.0), None, pts, PALM, WRIST, little) == {}


def test_a_pinch_that_keeps_the_order_is_not_touched():
    # thumb and index pinched on the index's side: the thumb keeps the long fingers' order
    pts = {"thumb": (345.0, 235.0), "index": (340.0, 226.0), "middle": (305.0, 200.0), "ring": (275.0, 208.0)}
    little = np.array([245.0, 230.0])
    assert wrt.drop_on_thumb(_tracker(), None, pts, PALM, WRIST, little) == {}
    assert pts["index"] == (340.0, 226.0)


def test_a_place_beyond_the_opposed_thumb_seen_from_the_wrist_is_refused():
    shown = {"thumb": np.array([285.0, 250.0]), "index": np.array([335.0, 210.0])}
    placed = {"middle": (300.0, 215.0), "ring": (270.0, 240.0)}  # the ring left of the thumb's ray
    assert wrt.thumb_side(placed, shown, ("thumb",), WRIST) == {"middle": (300.0, 215.0)}
    assert wrt.thumb_side(placed, shown, (), WRIST) == placed  # the thumb not free: as placed
    assert wrt.thumb_side(placed, {"thumb": shown["thumb"]}, ("thumb",), WRIST) == placed  # no index


def test_the_keys_are_on_and_checked():
    c = TrackerConfig()
    assert c.wall_report_on_thumb_r == 2.0 and c.wall_model_place_opposed_side
    assert c.wall_model_place_opposed and c.wall_model_place_opposed_wrist
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"wall_report_on_thumb_r": -1.0})


def test_a_grey_wall_render_never_runs_it(never_on_grey_wall):
    """The stereo pipeline's frames are grey; a grey wall render never runs the saturation-wall code."""
    never_on_grey_wall([(wrt, "drop_on_thumb"), (wrt, "thumb_side")], "CH",
                       {"wall_report_on_thumb_r": 2.0, "wall_model_place_opposed": True,
                        "wall_model_place_opposed_wrist": True, "wall_model_place_opposed_side": True})


ON = {"wall_model_place_opposed": True, "wall_model_place_opposed_wrist": True,
      "wall_report_on_thumb_r": 2.0, "wall_model_place_opposed_side": True}


def test_the_real_videos_opposed_thumb(real_run):
    """Real video 512-522: the middle's filter on the thumb's tip, the ring lost (with the four keys
    off, as at fd5e14f: lost on every frame 512-522). With the keys the middle and ring are placed on the index's side of the
    thumb; the filters' own path is the same."""
    # (wall_ring_bump, on since session 23, names the ring at its own bump on these frames: off in
    # the base run, so that the base shows the four keys' frames as they were)
    base = real_run({**{k: False if k != "wall_report_on_thumb_r" else 0.0 for k in ON}, "wall_ring_bump": 0.0}, 526)
    on = real_run({}, 526)  # (the defaults: all four on)
    four = []
    for i, (a, b) in enumerate(zip(base, on)):
        assert a.state == b.state
        if i < 505:
            continue
        assert a.filters == b.filters, i
        if 512 <= i <= 522:
            assert a.points["ring"] is None, i
            four.append(all(b.points.get(k) is not None for k in TIPS))
            w = np.array(b.points["wrist"])
            ang = {k: np.degrees(np.arctan2(*(np.array(b.points[k]) - w)[::-1])) for k in TIPS if b.points.get(k)}
            for k in set(b.extra.get("placed", [])) & {"middle", "ring"}:
                assert (ang[k] - ang["thumb"]) * (ang["index"] - ang["thumb"]) > 0, (i, k)
    assert sum(four) >= 6, four  # (7 of the 11 at 08506fc; 0 at fd5e14f)
