"""A long finger's point on the wrist's side of the palm centre withheld at reporting time
(``wall_report_wrist_side_r``, :mod:`handmimic.vision.wall_report_wrist`): constructed points and a
grey wall render (never runs)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_report_wrist as wrw
from handmimic.vision.config import TrackerConfig

PALM = np.array([300.0, 300.0])


def _tracker(r=0.5):
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_report_wrist_side_r": r}),
                           hand=SimpleNamespace(palm_radius=40.0))


def test_a_point_below_the_palm_centre_toward_the_wrist_is_withheld():
    wrist = PALM + np.array([0.0, 80.0])
    pts = {"thumb": (360.0, 340.0), "index": (310.0, 330.0), "middle": (305.0, 210.0), "ring": (280.0, 315.0)}
    # index 30 px (0.75 palm radii) toward the wrist; ring 15 px (0.375); the thumb is never judged
    assert wrw.drop_wrist_side(_tracker(0.5), pts, PALM, wrist) == {"index": (310.0, 330.0)}
    assert pts["index"] is None and pts["ring"] == (280.0, 315.0) and pts["thumb"] == (360.0, 340.0)
    pts["index"] = (310.0, 330.0)
    assert list(wrw.drop_wrist_side(_tracker(0.25), pts, PALM, wrist)) == ["index", "ring"]


def test_the_direction_is_the_wrists():
    # a wrist to the right: the same index point lies beside the palm centre, not toward the wrist
    pts = {"index": (310.0, 330.0)}
    assert wrw.drop_wrist_side(_tracker(0.5), pts, PALM, PALM + np.array([80.0, 0.0])) == {}
    assert wrw.drop_wrist_side(_tracker(0.5), dict(pts), PALM, PALM) == {}  # no direction: nothing


def test_a_withheld_point_the_model_did_not_place_is_kept():
    pts = {"index": (250.0, 260.0), "ring": None, "middle": None}  # index placed, ring not
    assert wrw.keep_unplaced(pts, {"index": (310.0, 330.0), "ring": (280.0, 330.0)}, {"index": (250.0, 260.0)}) == ["ring"]
    assert pts == {"index": (250.0, 260.0), "ring": (280.0, 330.0), "middle": None}


def test_the_key_is_on_and_checked():
    assert TrackerConfig().wall_report_wrist_side_r == 0.75 and TrackerConfig().wall_report_wrist_side_keep
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"wall_report_wrist_side_r": -0.5})


def test_a_grey_wall_render_never_runs_it(never_on_grey_wall):
    """The stereo pipeline's frames are grey; a grey wall render never runs the saturation-wall code."""
    never_on_grey_wall([(wrw, "drop_wrist_side")], "CH", {"wall_report_wrist_side_r": 0.5})


def test_the_opening_fists_index_left_by_the_wrist_is_placed_instead(real_run):
    """Real video 281-282: the index's filter stays on the palm's lower part (0.8 palm radii toward
    the wrist) while the fingers open blurred; reported there it reverses the index's order with
    middle and ring (the bench's swap frame 282). With the rule the model places it; the filters'
    own path is the same with the key on or off. (Frames 0-283: the fist opening fast at 270-283,
    motion blur.)"""
    off = real_run({"wall_report_wrist_side_r": 0.0}, 284)
    on = real_run({}, 284)  # (the default: 0.75)
    assert TrackerConfig().wall_report_wrist_side_r == 0.75
    lim = 0.75
    acted = []
    for i, (a, b) in enumerate(zip(off, on)):
        assert a.state == b.state
        if a.state != "tracking":
            continue
        assert a.filters == b.filters, i
        if a.points != b.points:
            acted.append(i)
            palm, wrist = np.array(b.extra["palm"]), np.array(b.points["wrist"])
            u = (wrist - palm) / np.hypot(*(wrist - palm))
            assert "index" in b.extra.get("placed", []), i
            assert float(np.dot(np.array(a.points["index"]) - palm, u)) > lim * b.palm_radius, i
            assert float(np.dot(np.array(b.points["index"]) - palm, u)) < lim * b.palm_radius, i
    # (278-280 too since session 17: with wall_model_place_opposed on the model places the withheld index
    # there, the opposed thumb left out of its order checks)
    assert on[-1].sat_wall and 282 in acted and len(acted) <= 6, acted
