"""hand/fold_creep.py (PipelineConfig.fold_creep_r): a folded point creeping in one view while the other
holds still is left out of the solve; a real motion (both views) or a fold in one view only is not."""
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.fold_creep import Creep
from handmimic.pipeline import PipelineConfig
from handmimic.vision.tracker import ViewResult

R = 8.0  # tip radius, px
FOLDED = {"left": {"index": True, "middle": True, "ring": True},
          "right": {"index": True, "middle": True, "ring": True}}


def _views(ring_l, ring_r, frame=0):
    base = {"thumb": (300.0, 300.0), "index": (200.0, 200.0), "middle": (220.0, 205.0), "wrist": (250.0, 400.0)}
    left = ViewResult(frame, "tracking", dict(base, ring=tuple(ring_l)), radius=R)
    right = ViewResult(frame, "tracking", dict(base, ring=tuple(ring_r)), radius=R)
    return left, right


def _run(track_l, track_r, folded=FOLDED, r=1.0):
    """Feed the ring's per-frame points of both views; returns each frame's creeping dict."""
    c = Creep(r, 0.3)
    out = []
    for k, (pl, pr) in enumerate(zip(track_l, track_r)):
        left, right = _views(pl, pr, k)
        out.append(c.creeping(left, right, folded))
    return out


def test_creep_in_one_view_is_found_and_dropped():
    still_l = [(240.0, 210.0)] * 12
    # the right view's ring rests 3 frames, then creeps 1.5 px a frame (down the image) for 8 frames
    right = [(100.0, 210.0)] * 4 + [(100.0, 210.0 + 1.5 * k) for k in range(1, 9)]
    got = _run(still_l, right)
    assert all(g == {} for g in got[:8])  # 6 px (0.75 radii) from the anchor: not yet
    assert got[-1] == {"ring": "right"}  # 12 px = 1.5 radii: creeping
    # apply: the ring's stereo point and the right ray are gone, the left tracker point is kept
    c = Creep(1.0, 0.3)
    for k, (pl, pr) in enumerate(zip(still_l, right)):
        left, rightv = _views(pl, pr, k)
        xyz = {"ring": np.zeros(3), "index": np.ones(3)}
        uv = {"ring": {"left": pl, "right": pr}}
        points = {"ring": {"left": list(pl), "right": list(pr), "xyz": [0.0, 0.0, 0.0], "source": "stereo"}}
        got = c.apply(left, rightv, FOLDED, xyz, uv, points)
    assert got == {"ring": "right"}
    assert "ring" not in xyz and "index" in xyz
    assert uv["ring"] == {"left": still_l[-1]}
    assert points["ring"]["xyz"] is None and "source" not in points["ring"]
    assert c.drops >= 1


def test_motion_in_both_views_is_not_creep():
    # both views' points move together (the finger still curls, or the hand moves)
    left = [(240.0, 210.0)] * 4 + [(240.0, 210.0 + 2.0 * k) for k in range(1, 9)]
    right = [(100.0, 210.0)] * 4 + [(100.0, 210.0 + 2.0 * k) for k in range(1, 9)]
    assert all(g == {} for g in _run(left, right))


def test_one_view_fold_has_no_anchor():
    folded = {"left": {"ring": True}, "right": {"ring": False}}
    right = [(100.0, 210.0)] * 4 + [(100.0, 210.0 + 3.0 * k) for k in range(1, 9)]
    assert all(g == {} for g in _run([(240.0, 210.0)] * 12, right, folded))


def test_no_anchor_before_both_views_rest():
    # the right point creeps from the first folded frame on: never at rest, so no anchor, no drop
    right = [(100.0, 210.0 + 3.0 * k) for k in range(12)]
    assert all(g == {} for g in _run([(240.0, 210.0)] * 12, right))


def test_config_key_validated_and_off_by_default():
    assert PipelineConfig().fold_creep_r is None
    assert PipelineConfig.from_dict({"fold_creep_r": 1.0}).fold_creep_r == 1.0
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"fold_creep_r": 0})
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"fold_creep_still_r": -1})


def test_hold_keeps_both_views_with_the_anchor():
    # a rectified pair: left camera at 0, right at +100 mm, f 500 px, centre (320, 240)
    def rays(uv):
        out = {}
        for f, views in uv.items():
            for v, p in views.items():
                o = np.array([0.0 if v == "left" else 100.0, 0.0, 0.0])
                out.setdefault(f, {})[v] = (o, np.array([(p[0] - 320) / 500.0, (p[1] - 240) / 500.0, 1.0]))
        return out

    still_l = [(240.0, 210.0)] * 12
    right = [(100.0, 210.0)] * 4 + [(100.0, 210.0 + 1.5 * k) for k in range(1, 9)]
    c = Creep(1.0, 0.3)
    for k, (pl, pr) in enumerate(zip(still_l, right)):
        left, rightv = _views(pl, pr, k)
        xyz = {"ring": np.zeros(3)}
        uv = {"ring": {"left": pl, "right": pr}}
        points = {"ring": {"left": list(pl), "right": list(pr), "xyz": [0.0, 0.0, 0.0], "source": "stereo"}}
        got = c.apply(left, rightv, FOLDED, xyz, uv, points, rays)
    assert got == {"ring": "right"}
    assert uv["ring"] == {"left": still_l[-1], "right": (100.0, 210.0)}  # the right view held at its anchor
    # the stereo point of (240, 210) and (100, 210): disparity 140 px -> z = 500 * 100 / 140 mm
    z = 500.0 * 100.0 / 140.0
    assert xyz["ring"] == pytest.approx([(240 - 320) / 500.0 * z, (210 - 240) / 500.0 * z, z], abs=1e-6)
    assert points["ring"]["right"] == [100.0, 210.0] and points["ring"]["source"] == "stereo"
