"""``wall_report_meas_off_hand_r`` (vision/wall_report_drop.drop_measured_off_hand, session 19): a
long finger measured this frame on the wall, far from any skin, is withheld from the report."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import segment
from handmimic.vision import wall_report_drop as wrd
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS

from test_track_wall_report import _mask, _tracker  # the constructed edge-on hand and a tracker stub
from test_track_wall_report import _run as _run_report


@pytest.fixture
def mask(monkeypatch):
    m = _mask()
    monkeypatch.setattr(segment, "hand_mask", lambda image, bg, b, pol: m[b[1]:b[3], b[0]:b[2]])
    return m


def test_a_tip_measured_on_the_wall_is_withheld(mask):
    tr = _tracker(wall_report_meas_off_hand_r=1.0)
    # the index measured 100 px right of the hand (the wall), the middle at the stack's end, the
    # ring on the stack: only the index is withheld
    pos = {"index": np.array([420.0, 120.0]), "middle": np.array([300.0, 192.0]), "ring": np.array([303.0, 200.0])}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    meas = {"index": True, "middle": True, "ring": True}
    assert wrd.drop_measured_off_hand(tr, None, pts, pos, meas) == ["index"]
    assert pts["index"] is None and pts["middle"] is not None and pts["ring"] is not None
    # unmeasured (a coasting filter: drop_off_hand's case), or put by another mechanism: kept
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wrd.drop_measured_off_hand(tr, None, pts, pos, {"index": False}) == []
    pts["index"] = (300.0, 200.0)
    assert wrd.drop_measured_off_hand(tr, None, pts, pos, meas) == []
    # a point just past the stack's end (1 tip radius of skin within reach): kept
    pos2 = {"index": np.array([300.0, 184.0])}
    pts2 = {"index": (300.0, 184.0)}
    assert wrd.drop_measured_off_hand(tr, None, pts2, pos2, {"index": True}) == []


def test_the_key_is_on_by_default_and_checked():
    cfg = TrackerConfig()
    assert cfg.wall_report_meas_off_hand_r == 1.0 and cfg.wall_report_meas_off_hand_keep
    assert not TrackerConfig.from_dict({"wall_report_meas_off_hand_r": 0.0,
                                        "wall_report_meas_off_hand_keep": False}).wall_report_meas_off_hand_keep
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"wall_report_meas_off_hand_r": -0.5})


def _run(real_run, over):
    """Per frame of the real video's first 190: the reported points, the filters' positions, the
    placed names (test_track_wall_report's run)."""
    return [(pts, filt, placed) for _, pts, filt, _, placed in _run_report(real_run, over, 190)]


def test_the_folded_fingers_wall_points_are_replaced_on_the_real_video(real_run):
    """Frames 59-77 (the index folded, its filter measured on the wall above the hand) and 177 (the
    ring folded, measured on the wall left of the middle): withheld, and the hand model places
    them on the curled fingers (looked at on overlays). The filters' path is the same."""
    off = _run(real_run, {"wall_report_meas_off_hand_r": 0.0})
    on = _run(real_run, {"wall_report_meas_off_hand_r": 1.0, "wall_report_meas_off_hand_keep": False})
    assert [o[1] for o in off] == [o[1] for o in on]  # reported points only
    changed = [i for i in range(len(on)) if on[i][0] != off[i][0]]
    assert len(changed) >= 8 and all(55 <= i <= 80 or 170 <= i <= 180 for i in changed), changed
    for i in changed:
        diff = [k for k in TIPS if on[i][0].get(k) != off[i][0].get(k)]
        assert len(diff) >= 1
        for k in diff:
            assert off[i][0][k] is not None
            if on[i][0].get(k) is not None:
                assert k in on[i][2]  # placed by the model
                # the wall point lay far from the placed one (on the curled finger)
                assert np.hypot(*(np.array(on[i][0][k]) - np.array(off[i][0][k]))) > 40.0
