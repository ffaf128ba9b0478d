"""A lost folded finger's knuckle on a colour wall (``wall_finger_fold``,
:mod:`handmimic.vision.wall_fold`): on the real video the index folds over the palm in frames
58-78 (its 3-D wrist-to-tip distance 0.56-0.59 of frame 0's) and its filter is lost every third
frame; its knuckle is the outline's rounded end at about (789, 242) px (read off the stills).
With the key on the point is reported there, with it off the index is missing; the filters'
own path (every point a held filter reports) is the same either way."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_fold
from handmimic.vision.tracker import TIPS, FingertipTracker, TrackerConfig

KNUCKLE = np.array([789.0, 242.0])  # the folded index's knuckle, frames 58-75 (stills, +-6 px)


@pytest.fixture(scope="module")
def first_frames(real_video):
    return real_video(79)


def _run(frames, over):
    tr = FingertipTracker(TrackerConfig.from_dict(over))
    out = []
    for f in frames:
        res = tr.update(f)
        out.append((res.state, dict(res.points), {k: not tr.finger_lost.get(k, False) for k in TIPS}))
    return tr, out


def test_folded_index_is_reported_at_its_knuckle(first_frames):
    tr_off, off = _run(first_frames, {"wall_finger_fold": False, "wall_model_place": False})
    assert TrackerConfig().wall_finger_fold  # on by default
    tr_on, on = _run(first_frames, {"wall_finger_fold": True, "wall_model_place": False})
    assert tr_on.bg.kind == "wall" and tr_on.bg.skin == "sat"
    r = tr_on.hand.radius
    lost = [i for i in range(58, 79) if off[i][0] == "tracking" and off[i][1]["index"] is None]
    assert len(lost) >= 5  # the episode the key is for
    found = 0
    for i in lost:
        p = on[i][1]["index"]
        if p is not None:
            found += 1
            assert np.hypot(*(np.array(p) - KNUCKLE)) < 2.5 * r, (i, p)  # on the knuckle, not in the air
        assert not on[i][2]["index"]  # the filter itself stays lost
    assert found >= len(lost) - 2
    # the same path: every held filter's point equal with the key on or off
    for (s0, p0, h0), (s1, p1, h1) in zip(off, on):
        assert s0 == s1 and h0 == h1
        for k in TIPS:
            if h0[k] and p0[k] is not None:
                assert np.allclose(p0[k], p1[k], atol=1e-6)


def test_bump_and_valleys():
    flank = np.linspace(0.3, 0.7, 20)  # a neighbour's side rising to the sector's end: no bump
    assert wall_fold._bump(flank) is None and wall_fold._bump(flank[::-1]) is None
    x = np.concatenate([np.linspace(0.6, 0.3, 8), [0.35, 0.42, 0.47, 0.5, 0.47, 0.41], np.linspace(0.35, 0.65, 8)])
    j = wall_fold._bump(x)
    assert j == 11 and x[j] == 0.5  # the rounded end between two flanks
    a, b = wall_fold._valleys(x)
    assert x[a] == pytest.approx(0.3) and x[b] == pytest.approx(0.35)


def test_wall_finger_fold_never_runs_off_a_saturation_wall():
    tr = FingertipTracker(TrackerConfig.from_dict({"wall_finger_fold": True}))
    tr.bg = type("B", (), {"kind": "dark", "skin": None})()
    assert not tr._sat_wall


@pytest.mark.parametrize("bad", [{"wall_finger_fold_lo": 0.9}, {"wall_finger_fold_half": 0.0},
                                 {"wall_finger_fold_inset": -1.0}, {"wall_finger_fold_clear": -0.1}])
def test_wall_finger_fold_keys_are_validated(bad):
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict(bad)
