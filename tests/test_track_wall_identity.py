"""The lost finger kept off tips other filters hold, on a colour wall (wall_identity.py)."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_identity
from handmimic.vision.associate import BIG
from handmimic.vision.extract import Candidate
from handmimic.vision.handinit import FIVE
from handmimic.vision.tracker import TrackerConfig


def _fake(lost: set[str], clear_r: float = 1.0):
    return SimpleNamespace(cfg=SimpleNamespace(wall_reacquire_clear_r=clear_r, wall_reacquire_on_hand=False), hand=SimpleNamespace(radius=10.0),
                           finger_lost={k: k in lost for k in FIVE})


PREDS = {"thumb": np.array([300.0, 200.0]), "index": np.array([250.0, 100.0]), "middle": np.array([200.0, 90.0]),
         "ring": np.array([150.0, 100.0]), "little": np.array([100.0, 130.0])}


def test_clear_lost_blocks_only_the_lost_finger_on_held_tips():
    trk = _fake({"ring"})
    # candidates: on the little's tip (4 px off), on the ring's own open place, on the middle's tip (12 px: > 1 r)
    C = np.array([[104.0, 130.0], [150.0, 100.0], [200.0, 102.0]])
    cost = np.ones((5, 3))
    wall_identity.clear_lost(trk, None, cost, FIVE, C, PREDS)
    ring = FIVE.index("ring")
    assert cost[ring, 0] == BIG  # the little's tip: held by the little's filter
    assert cost[ring, 1] == 1.0 and cost[ring, 2] == 1.0  # its own place; 1.2 r from the middle's tip
    others = [i for i in range(5) if i != ring]
    assert np.all(cost[others] == 1.0)  # tracked fingers keep every candidate


def test_clear_lost_ignores_lost_holders_and_off():
    # the little lost too: its (stale) prediction holds nothing
    trk = _fake({"ring", "little"})
    C = np.array([[100.0, 130.0]])
    cost = np.ones((5, 1))
    wall_identity.clear_lost(trk, None, cost, FIVE, C, PREDS)
    assert np.all(cost == 1.0)
    # the key at 0: the check is off
    trk = SimpleNamespace(cfg=SimpleNamespace(wall_reacquire_clear_r=0.0), _sat_wall=True)
    assert not wall_identity.active(trk)


def _cand(u, v):
    return Candidate(uv=np.array([u, v]), direction=np.array([0.0, -1.0]), score=0.9, count=5, radius=10.0,
                     centroid=np.array([u, v + 5.0]))


def test_clear_found_drops_a_lost_fingers_fold_tip_on_a_neighbour():
    trk = _fake({"index"})
    found = {"index": _cand(201.0, 91.0),
             "ring": _cand(100.0, 131.0)}
    wall_identity.clear_found(trk, found, PREDS)
    assert "index" not in found  # lost, on the middle's tip
    assert "ring" in found  # not lost: the fold search's own business


def test_config_rejects_negative_clear_r():
    with pytest.raises(HandmimicError, match="wall_reacquire_clear_r"):
        TrackerConfig(wall_reacquire_clear_r=-1.0)


def test_real_video_no_finger_on_a_held_tip(real_run):
    """Frames 159-173 (the ring lost at 153 was re-acquired on the little's tip, where the
    little's filter was) and 314-333 (a thumb-index pinch: the lost index re-acquired on the
    middle's tip at 313, then every finger shifted by one): no reported tip lies within one tip
    radius of the little's filter or of another reported tip."""
    res = real_run({"method": "refined", "wall_reacquire_clear_r": 1.0}, 334)  # (one OpenCV thread)
    assert res[-1].bg_kind == "wall" and res[-1].bg_skin == "sat"
    r = res[-1].radius
    for i in list(range(159, 174)) + list(range(314, 334)):
        pts = {k: np.array(v) for k, v in res[i].points.items() if v is not None and k != "wrist"}
        little = np.array(res[i].extra["little"])
        for k, p in pts.items():
            assert np.hypot(*(p - little)) > r, (i, k, "on the little's tip")
        names = sorted(pts)
        for a in range(len(names)):
            for b in range(a + 1, len(names)):
                assert np.hypot(*(pts[names[a]] - pts[names[b]])) > r, (i, names[a], names[b])


def test_pair_checks_flag_a_shift_by_one_that_keeps_the_order(bench_tracker):
    """A thumb-index pinch from frame 10 (the true index tip moves to the thumb's) tracked with
    every finger shifted by one (index on the middle's tip, middle on the ring's, ring on the
    little's): the angular order holds, so the order check passes it; the pair checks flag
    every shifted frame ("pinch": thumb and index touch in truth, tracked apart; "coincide":
    the ring's point on the little's filter)."""
    B = bench_tracker
    from handmimic.vision.tracker import TIPS

    n = 30
    J = np.zeros((n, 21, 3))
    ang = {"thumb": 50.0, "index": 18.0, "middle": 0.0, "ring": -15.0, "little": -30.0}
    for k, a in ang.items():
        i = B.TRUTH_TIP5[k]
        J[:, i, 1] = 0.15 * np.sin(np.radians(a))
        J[:, i, 2] = 0.15 * np.cos(np.radians(a))
    J[10:, B.TRUTH_TIP5["index"]] = J[10:, B.TRUTH_TIP5["thumb"]] * 0.95  # the pinch

    def img(t, k):
        y, z = J[t, B.TRUTH_TIP5[k], 1], J[t, B.TRUTH_TIP5[k], 2]
        return (500.0 - 2000 * y, 500.0 - 2000 * z)

    track = []
    for t in range(n):
        d = {"wrist": (500.0, 500.0), "little": img(t, "little")}
        if t < 10:
            d.update({k: img(t, k) for k in TIPS})
        else:
            d.update({"thumb": img(t, "thumb"), "index": img(t, "middle"), "middle": img(t, "ring"),
                      "ring": img(t, "little")})
        track.append(d)
    sc = B.real_swap_checks(track, J)
    assert sc["order_swapped_frames"] == 0  # the order is kept: the old checks miss it
    assert sc["pinch_apart_frames"] == n - 10 and "thumb-index" in sc["pinch_pairs"]
    assert sc["coincide_frames"] == n - 10 and sc["coincide_pairs"].get("ring-little") == n - 10
    assert sc["all_four_no_flag_pairs"] == pytest.approx(10 / n)
    # the truth's own projection passes every check
    good = [{"wrist": (500.0, 500.0), **{k: img(t, k) for k in TIPS + ("little",)}} for t in range(n)]
    ok = B.real_swap_checks(good, J)
    assert ok["pinch_apart_frames"] == 0 and ok["coincide_frames"] == 0 and ok["all_four_no_flag_pairs"] == 1.0


def test_little_merge_drops_a_tip_sitting_on_the_little():
    trk = _fake(set())
    trk.cfg = SimpleNamespace(wall_little_merge=True, merge_dist_r=0.6, merge_frames=3)
    trk._sat_wall = True
    trk.folded = {k: False for k in FIVE}
    pos = dict(PREDS)
    pos["ring"] = pos["little"] + np.array([3.0, 0.0])  # 0.3 r: on the little's tip
    assert not wall_identity.little_merge(trk, pos)
    assert not wall_identity.little_merge(trk, pos)
    assert wall_identity.little_merge(trk, pos)  # the third frame in a row
    assert trk.finger_lost["ring"] and not trk.finger_lost["little"]
    assert not any(trk.finger_lost[k] for k in ("thumb", "index", "middle"))
    # off the saturation wall: nothing
    trk2 = _fake(set())
    trk2.cfg, trk2._sat_wall, trk2.folded = trk.cfg, False, dict(trk.folded)
    for _ in range(4):
        assert not wall_identity.little_merge(trk2, pos)
    assert not trk2.finger_lost["ring"]


def test_merge_drop_prefers_the_recently_reacquired():
    trk = SimpleNamespace(cfg=SimpleNamespace(wall_merge_recent=True), _sat_wall=True, frame=0)
    trk.frame = 100
    wall_identity.note_reacquired(trk, "middle")
    trk.frame = 313
    wall_identity.note_reacquired(trk, "index")
    trk.frame = 318
    # the tracker would drop the middle; the index was re-acquired on its tip 5 frames ago
    assert wall_identity.merge_drop(trk, "index", "middle", "middle") == "index"
    trk.frame = 400  # both re-acquisitions old: the tracker's choice stands
    assert wall_identity.merge_drop(trk, "index", "middle", "middle") == "middle"
    trk.cfg.wall_merge_recent = False
    trk.frame = 318
    assert wall_identity.merge_drop(trk, "index", "middle", "middle") == "middle"
