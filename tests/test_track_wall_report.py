"""The edge-on hand's thumb looked for from a palm centre moved toward the wrist
(``wall_thumb_peak_low_r``, :mod:`handmimic.vision.wall_thumb_low`) and the reported long-finger
points withheld at reporting time (``wall_report_off_hand_r``, ``wall_report_coincide``,
:mod:`handmimic.vision.wall_report_drop`): constructed hands (a patched ``hand_mask``) and the
real video's edge-on hand (frames 556-580)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import segment, wall_fold
from handmimic.vision import wall_report_drop as wrd
from handmimic.vision import wall_thumb_low as wtl
from handmimic.vision import wall_thumb_peak as wtp
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS

PALM = np.array([300.0, 300.0])  # the true palm centre of the constructed hand
WRIST = np.array([300.0, 380.0])
OPEN = {"thumb": (60.0, -20.0), "index": (35.0, -90.0), "middle": (5.0, -100.0),
        "ring": (-25.0, -92.0), "little": (-55.0, -70.0)}
THUMB_DIR = -30.0  # deg: the thumb up and to the right of the true palm centre


def _mask(thumb_len=75.0, stack_len=110.0):
    m = np.zeros((600, 600), np.uint8)
    cv2.circle(m, (300, 300), 40, 255, -1)
    cv2.line(m, (300, 300), (300, int(300 - stack_len)), 255, 20)  # index..little stacked edge-on
    a = math.radians(THUMB_DIR)
    cv2.line(m, (300, 300), (int(round(300 + thumb_len * math.cos(a))), int(round(300 + thumb_len * math.sin(a)))),
             255, 14)
    return m


@pytest.fixture
def mask(monkeypatch):
    box = {"m": _mask()}
    monkeypatch.setattr(wall_fold, "hand_mask", lambda image, bg, b, pol: box["m"][b[1]:b[3], b[0]:b[2]])
    monkeypatch.setattr(segment, "hand_mask", lambda image, bg, b, pol: box["m"][b[1]:b[3], b[0]:b[2]])
    return box


def _tracker(**over):
    hand = SimpleNamespace(tips={k: PALM + np.array(v) for k, v in OPEN.items()}, palm_centre=PALM.copy(),
                           radius=8.0, palm_radius=40.0, polarity=1)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_thumb_peak": True, **over}), hand=hand, bg=None,
                           _shape=(600, 600), finger_lost={}, _off_hand={}, frame=100, _reacquired={})


def test_a_palm_centre_slid_to_the_thumbs_base_sees_the_thumb_from_nearer_the_wrist(mask):
    # the tracker's palm centre 50 px up and 20 px right of the true one (at the thumb's base): from
    # there the thumb's bump is no bump; from 1.2 palm radii nearer the wrist it is
    high = PALM + np.array([20.0, -50.0])
    wrist = high + (WRIST - PALM)
    shown = {"thumb": np.array([300.0, 215.0]), "ring": np.array([302.0, 205.0])}  # both on the stack
    tr = _tracker(wall_thumb_peak_low_r=1.2)
    assert wtp.thumb_peak(tr, None, high, wrist, shown) is None
    got = wtl.thumb_peak_low(tr, None, high, wrist, shown)
    assert got is not None
    tip, palm2, wrist2 = got
    a = math.radians(THUMB_DIR)
    end = PALM + 75.0 * np.array([math.cos(a), math.sin(a)])
    assert np.hypot(*(np.array(tip) - end)) < 12.0  # on the thumb's end
    assert np.allclose(wrist2 - palm2, wrist - high)  # the wrist moved with the centre
    # off, or every long finger reported: nothing
    assert wtl.thumb_peak_low(_tracker(wall_thumb_peak_low_r=0.0), None, high, wrist, shown) is None
    full = {**shown, "index": np.array([300.0, 200.0]), "middle": np.array([301.0, 198.0])}
    assert wtl.thumb_peak_low(tr, None, high, wrist, full) is None


def test_a_filter_coasting_over_the_wall_is_withheld(mask):
    tr = _tracker(wall_report_off_hand_r=0.5)
    pos = {"index": np.array([420.0, 120.0]), "middle": np.array([300.0, 195.0]), "ring": np.array([303.0, 200.0])}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    tr._off_hand = {"index": 1, "middle": 1, "ring": 0}
    # the index coasts over the wall: withheld; the middle is off by the filter's count but on skin
    assert wrd.drop_off_hand(tr, None, pts, pos, {"index": False, "middle": False, "ring": True}) == ["index"]
    assert pts["index"] is None and pts["middle"] is not None
    # measured this frame, or put by another mechanism (not the filter's own point): kept
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wrd.drop_off_hand(tr, None, pts, pos, {"index": True}) == []
    pts["index"] = (300.0, 200.0)
    assert wrd.drop_off_hand(tr, None, pts, pos, {}) == []


def test_two_filters_on_one_tip_the_later_reacquired_is_withheld():
    tr = _tracker(wall_report_coincide="recent")
    pos = {"index": np.array([300.0, 190.0]), "middle": np.array([301.0, 191.0]), "ring": np.array([270.0, 200.0])}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    tr._reacquired = {"index": 95, "middle": 10}
    assert wrd.drop_coincident(tr, pts, pos, PALM) == ["index"]
    assert pts["index"] is None and pts["middle"] is not None
    tr._reacquired = {"index": 40, "middle": 10}  # re-acquired 60 frames ago: not recent
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wrd.drop_coincident(tr, pts, pos, PALM) == []
    # "angle": the point straight up from the palm centre is the middle's direction, not the index's
    tr = _tracker(wall_report_coincide="angle")
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    tr._turn_est = 0.0
    assert wrd.drop_coincident(tr, pts, pos, PALM) == ["index"]


def test_settled_keeps_both_where_the_other_came_back_recently_too():
    # the real video's 124: the ring back on its own tip where the middle's filter, itself back 17
    # frames before (on the ring's tip), sat; "recent" withholds the ring, "settled" neither
    pos = {"index": np.array([340.0, 190.0]), "middle": np.array([300.0, 190.0]), "ring": np.array([301.0, 191.0])}
    for mode, want in (("recent", ["ring"]), ("settled", [])):
        tr = _tracker(wall_report_coincide=mode)
        tr._reacquired = {"middle": 83, "ring": 100}
        pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
        assert wrd.drop_coincident(tr, pts, pos, PALM) == want
        assert (pts["ring"] is None) == (want == ["ring"]) and pts["middle"] is not None
    # the pinch's 313: the middle held its tip since frame 10, the index came back on it: withheld
    tr = _tracker(wall_report_coincide="settled")
    tr._reacquired = {"middle": 10, "ring": 100}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wrd.drop_coincident(tr, pts, pos, PALM) == ["ring"] and pts["ring"] is None
    # never re-acquired (set up by the open hand) counts as settled; apart (beyond merge_dist_r): kept
    tr._reacquired = {"ring": 95}
    pts = {k: (float(p[0]), float(p[1])) for k, p in pos.items()}
    assert wrd.drop_coincident(tr, pts, pos, PALM) == ["ring"]
    far = {**pos, "ring": np.array([310.0, 191.0])}  # 10 px > 0.6 x 8 px
    pts = {k: (float(p[0]), float(p[1])) for k, p in far.items()}
    assert wrd.drop_coincident(tr, pts, far, PALM) == [] and pts["ring"] is not None


def test_keys_are_off_by_default_and_checked():
    cfg = TrackerConfig()
    assert cfg.wall_report_off_hand_r == 0.0 and cfg.wall_thumb_peak_low_r == 1.0
    assert cfg.wall_report_coincide == "settled" and cfg.wall_report_coincide_keep  # (session 18)
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"wall_report_coincide": "both"})
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"wall_thumb_peak_low_r": -1.0})


def _run(real_run, over, n=581):
    """Per frame of the real video's first ``n`` (581: frames 0-580, the edge-on hand at 556-580):
    the state, the reported points, the filters' positions, thumb_low and the placed names."""
    return [(r.state, r.points, r.filters, bool(r.extra.get("thumb_low")), list(r.extra.get("placed") or []))
            for r in real_run(over, n)]


def test_the_edge_on_hands_thumb_from_nearer_the_wrist_on_the_real_video(real_run):
    # (wall_thumb_peak_far_r off in both: its reseat moves the thumb's filter where the low bump
    # shows far from it; tests/test_track_wall_thumb_far.py. wall_thumb_peak_hide off in both: it
    # reports the hidden thumb at its hide point on the thin frames; tests/test_track_wall_thumb_hide.py)
    no = {"wall_thumb_peak_far_r": 0.0, "wall_thumb_peak_hide": 0}
    off = _run(real_run, {"wall_thumb_peak_low_r": 0.0, **no})
    on = _run(real_run, {"wall_thumb_peak_low_r": 1.0, **no})
    assert [o[2] for o in off] == [o[2] for o in on]  # the filters' own path is the same
    acted = [i for i in range(len(on)) if on[i][3]]
    assert len(acted) >= 5 and all(560 <= i <= 580 for i in acted)  # 563-574 at the time of writing
    # (wall_thumb_peak_thin, on since session 20, withholds the thumb where the bump is the index's:
    # 563-566 at the time of writing; the rest are the thumb's own bump)
    acted = [i for i in acted if on[i][1]["thumb"] is not None and off[i][1]["thumb"] is not None]
    assert len(acted) >= 5
    for i in acted:
        pts = on[i][1]
        t = np.array(pts["thumb"])
        assert np.hypot(*(t - np.array(off[i][1]["thumb"]))) > 12.0  # moved off the stacked fingers
        # the thumb sticks out right of the edge-on hand's measured points (the placed ones lie in
        # the V under the thumb: 563-566 up to 2 px right of it)
        others = [np.array(p) for k, p in pts.items() if k in TIPS and k != "thumb" and p is not None
                  and k not in on[i][4]]
        assert all(t[0] > p[0] + 20.0 for p in others)


def test_a_grey_wall_render_never_runs_them(never_on_grey_wall):
    """The stereo pipeline's frames are grey (Sequence yields 2-D frames); a grey wall render never
    runs the saturation-wall code, these rules included."""
    never_on_grey_wall([(wtl, "thumb_peak_low"), (wrd, "drop_off_hand"), (wrd, "drop_coincident"),
                        (wrd, "drop_measured_off_hand")], "TIM",
                       {"wall_report_off_hand_r": 0.5, "wall_report_coincide": "settled",
                        "wall_report_coincide_keep": True})


def test_the_pinchs_index_on_the_middles_tip_is_withheld_on_the_real_video(real_run):
    """Frames 311-316: the index, lost in the thumb-index pinch, comes back at 313 on the middle's
    tip (the middle's filter held it since its last re-acquisition at 131); ``settled`` withholds
    the index there (the hand model places it), the filters' path is the same, and with
    ``wall_report_coincide_keep`` no frame loses a tip the default run reports."""
    off = _run(real_run, {"wall_report_coincide": "off"}, 330)
    on = _run(real_run, {}, 330)  # the defaults: settled, keep
    assert [o[2] for o in off] == [o[2] for o in on]  # reported points only
    both = lambda o, k: o[1].get(k) is not None  # noqa: E731
    for i in range(313, 317):
        pi, pm = np.array(off[i][1]["index"]), np.array(off[i][1]["middle"])
        assert np.hypot(*(pi - pm)) < 2.0  # off: two filters on the middle's tip
        qi, qm = np.array(on[i][1]["index"]), np.array(on[i][1]["middle"])
        assert np.hypot(*(qi - qm)) > 20.0 and "index" in on[i][4]  # on: the index placed apart
        assert np.allclose(qm, pm)  # the middle keeps its tip
    for o, n in zip(off, on):
        assert all(both(n, k) for k in TIPS if both(o, k))
    changed = [i for i in range(len(on)) if on[i][1] != off[i][1]]
    assert changed and all(300 <= i <= 330 for i in changed), changed
