"""The lost thumb folded across the palm on a colour wall (``wall_thumb_fold``,
:func:`handmimic.vision.thumb.wall_fold`): on the real video (frames 15-33 the thumb lies
across the palm, its tip near the ring finger's base, at about (708, 284) px, read off the
stills) it is reported there; without the key it is lost; a grey wall never runs it."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.vision.tracker import FingertipTracker, TrackerConfig

TIP = np.array([708.0, 284.0])  # the folded thumb's tip in frames 17-30 (stills, +-6 px)


@pytest.mark.parametrize("on", [True, False])
def test_folded_thumb_is_reported_on_the_palm(real_run, on):
    run = real_run({"wall_thumb_fold": on}, 31)
    pts = [r.points.get("thumb") if r.state == "tracking" else None for r in run]
    assert run[-1].bg_kind == "wall" and run[-1].bg_skin == "sat"
    fold = pts[17:31]
    if on:
        assert all(p is not None for p in fold)
        err = [float(np.hypot(*(np.array(p) - TIP))) for p in fold]
        assert max(err) < 2.0 * run[-1].radius, err  # on the tip, not on a crease or in the air
    else:
        assert all(p is None for p in fold)  # the filter coasted in the air and was lost
    # the other tips stay as they were (the hold only fills the lost thumb's point)
    assert all(p is not None for p in pts[:12])


def test_wall_thumb_fold_runs_on_a_saturation_wall_with_refined_only():
    rng = np.random.default_rng(0)
    img = np.clip(np.full((120, 160, 3), 128.0) + rng.normal(0, 2, (120, 160, 3)), 0, 255).astype(np.uint8)
    for method, colour, expect in (("refined", False, False), ("paper", False, False)):
        tr = FingertipTracker(TrackerConfig.from_dict({"method": method, "background": "wall"}))
        tr.update(img if colour else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
        assert tr._wall_thumb_on() is expect
    tr = FingertipTracker(TrackerConfig.from_dict({"method": "paper", "background": "wall"}))
    tr.bg = type("B", (), {"kind": "wall", "skin": "sat"})()
    assert not tr._wall_thumb_on()
    tr.cfg = TrackerConfig.from_dict({"method": "refined"})
    assert tr._wall_thumb_on()
    tr.cfg = TrackerConfig.from_dict({"method": "refined", "wall_thumb_fold": False})
    assert not tr._wall_thumb_on()


@pytest.mark.parametrize("bad", [{"wall_thumb_fold_reach_min": 1.2}, {"wall_thumb_fold_low": 1.0},
                                 {"wall_thumb_fold_keep": -1}, {"wall_thumb_fold_arrive_frames": 0},
                                 {"wall_thumb_fold_change": 0}])
def test_wall_thumb_fold_keys_are_validated(bad):
    from handmimic.errors import HandmimicError
    with pytest.raises(HandmimicError, match=next(iter(bad))):
        TrackerConfig.from_dict(bad)
