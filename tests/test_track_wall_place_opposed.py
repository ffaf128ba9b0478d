"""A thumb across the palm left out of wall_model_place's neighbours (``wall_model_place_opposed``,
:mod:`handmimic.vision.wall_place_opposed`): constructed hands (the open hand at set-up, the mask's
outline given by a patched ray cast), the real video's opposed thumb (frames 500-530) and a grey
wall render (never runs)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.vision import wall_model_place as wmp
from handmimic.vision import wall_place_opposed as wpo
from handmimic.vision.config import TrackerConfig

PALM = np.array([300.0, 300.0])
WRIST = np.array([300.0, 380.0])
# an open right hand, palm toward the camera (image coordinates, y down): thumb..little
OPEN = {"thumb": (60.0, -20.0), "index": (35.0, -90.0), "middle": (5.0, -100.0),
        "ring": (-25.0, -92.0), "little": (-55.0, -70.0)}
# the thumb across the palm, its tip over the ring's base (between middle and little around the palm centre)
OPPOSED = PALM + np.array([-12.0, -35.0])


def _tracker(**over):
    hand = SimpleNamespace(tips={k: PALM + np.array(v) for k, v in OPEN.items()}, palm_centre=PALM.copy(),
                           radius=8.0, palm_radius=40.0)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_model_place_opposed": True, **over}), hand=hand,
                           _on_hand=lambda image, p, r: True, _shape=(600, 600))


@pytest.fixture
def reach(monkeypatch):
    """The mask's outline far along every ray."""
    monkeypatch.setattr(wmp, "ray_reach", lambda tr, image, palm, dirs, far: (np.full(len(dirs), 1e4), None, None))


def _shown(thumb=OPPOSED, names=("index", "middle", "little")):
    out = {k: PALM + np.array(OPEN[k]) for k in names}
    if thumb is not None:
        out["thumb"] = np.asarray(thumb, float)
    return out


def test_an_opposed_thumb_is_left_out_and_the_lost_ring_placed(reach):
    tr = _tracker()
    shown = _shown()
    assert wmp.place(tr, None, PALM, shown, WRIST) == {}  # the thumb among the long fingers: no order
    free = wpo.free_thumb(tr, None, PALM, WRIST, shown)
    assert free == ("thumb",)
    got = wmp.place(tr, None, PALM, shown, WRIST, free, True)
    assert set(got) == {"ring"}
    assert np.hypot(*(np.array(got["ring"]) - (PALM + np.array(OPEN["ring"])))) < 1.0
    assert "thumb" not in got  # never placed, its reported point stays the caller's


def test_the_wrist_check_keeps_the_thumb_unless_told(reach):
    tr = _tracker()
    shown = _shown(thumb=PALM + np.array([5.0, -30.0]))  # between index and middle around the palm centre
    free = wpo.free_thumb(tr, None, PALM, WRIST, shown)
    assert free == ("thumb",)
    # seen from this wrist the thumb lies beyond the index as well: refused unless the wrist check leaves it out
    assert wmp.place(tr, None, PALM, shown, WRIST, free, False) == {}
    assert set(wmp.place(tr, None, PALM, shown, WRIST, free, True)) == {"ring"}
    # seen from a wrist to the little's side the thumb keeps its place beyond the index: placed
    assert set(wmp.place(tr, None, PALM, shown, PALM + np.array([-100.0, 80.0]), free, False)) == {"ring"}


def test_a_thumb_in_order_or_long_fingers_out_of_order_free_nothing():
    tr = _tracker()
    assert wpo.free_thumb(tr, None, PALM, WRIST, _shown(thumb=PALM + np.array(OPEN["thumb"]))) == ()
    assert wpo.free_thumb(tr, None, PALM, WRIST, _shown(thumb=None)) == ()
    swapped = _shown()
    swapped["index"], swapped["little"] = swapped["little"], swapped["index"]  # stacked: no order to judge by
    assert wpo.free_thumb(tr, None, PALM, WRIST, swapped) == ()
    tr._on_hand = lambda image, p, r: p[0] > PALM[0]  # of index and little only the index on the mask
    assert wpo.free_thumb(tr, None, PALM, WRIST, _shown(names=("index", "little"))) == ()


def test_the_keys_are_on_by_default():
    cfg = TrackerConfig()  # (on since session 17, with wall_report_on_thumb_r and wall_model_place_opposed_side)
    assert cfg.wall_model_place_opposed and cfg.wall_model_place_opposed_wrist


def test_a_grey_wall_render_never_runs_it(never_on_grey_wall):
    """The stereo pipeline's frames are grey; a grey wall render never runs the saturation-wall code."""
    never_on_grey_wall([(wpo, "free_thumb")], "TIR", {"wall_model_place_opposed": True})
