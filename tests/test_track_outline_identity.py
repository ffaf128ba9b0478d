"""The fingers' sectors between the valleys of the hand's outline (outline_identity.py)."""

import math

import cv2
import numpy as np

from handmimic.vision import outline_identity as oi
from handmimic.vision.handinit import FIVE

PALM = np.array([200.0, 260.0])
# a right hand seen from its palm, fingers up: the thumb on the right (image angles, y up)
ANG = {"thumb": 20.0, "index": 65.0, "middle": 90.0, "ring": 115.0, "little": 140.0}
LEN = {"thumb": 70.0, "index": 90.0, "middle": 100.0, "ring": 90.0, "little": 70.0}
BASE_R, WIDTH = 55.0, 22


def _unit(deg):
    a = math.radians(deg)
    return np.array([math.cos(a), -math.sin(a)])


def _hand(folded=()):
    """A drawn hand mask (uint8, 480 x 400) and its tips, bases and directions (px, unit)."""
    m = np.zeros((480, 400), np.uint8)
    cv2.circle(m, tuple(int(v) for v in PALM), 62, 255, -1)
    cv2.rectangle(m, (150, 260), (250, 479), 255, -1)  # the forearm to the image's edge
    tips, bases, dirs = {}, {}, {}
    for k in FIVE:
        d = _unit(ANG[k])
        b = PALM + BASE_R * d
        t = b + LEN[k] * d
        bases[k], tips[k], dirs[k] = b, t, d
        if k in folded:
            continue  # folded over the palm: no finger above the outline
        cv2.line(m, tuple(int(v) for v in b), tuple(int(v) for v in t), 255, WIDTH)
        cv2.circle(m, tuple(int(v) for v in t), WIDTH // 2, 255, -1)
    return m, tips, bases, dirs


def _setup():
    m, tips, bases, dirs = _hand()
    found = oi.valleys(m, (0, 0), 0.8 * WIDTH / 2)
    ref = oi.setup_valleys(tips, PALM, found, 0.3 * 62)
    rel = {k: v - PALM for k, v in tips.items()}
    ax = oi.axes(dirs, rel, ref)
    side = oi.axis_side(dirs, tips)
    return ref, ax, side, tips, dirs


def test_setup_valleys_lie_between_neighbouring_fingers():
    ref, _, _, tips, _ = _setup()
    assert all(v is not None for v in ref)
    for k, (a, b) in enumerate(zip(FIVE[:-1], FIVE[1:])):
        ang = math.degrees(math.atan2(-ref[k][1], ref[k][0]))
        assert ANG[a] < ang < ANG[b]  # the notch between the two fingers' bases
        # at the fingers' roots: about the base radius from the palm centre, not out at the tips
        assert 0.6 * BASE_R < float(np.hypot(*ref[k])) < BASE_R + 25


def _judge(seen, ax, side, name, uv, d=None):
    return oi.sector_ok(name, np.asarray(uv, float), PALM, seen, ax, 0.0, 0.9 * 62, 0.5 * WIDTH / 2, d, side)


def test_each_tip_in_its_own_sector_and_not_in_a_neighbours():
    ref, ax, side, tips, dirs = _setup()
    m, *_ = _hand()
    seen = oi.match(ref, PALM, 0.0, oi.valleys(m, (0, 0), 0.8 * WIDTH / 2), 0.7 * 62)
    assert all(p is not None for p in seen)
    for use_dir in (False, True):
        for k in FIVE[1:]:
            assert _judge(seen, ax, side, k, tips[k], dirs[k] if use_dir else None), (k, use_dir)
        # a filter on a neighbour's tip (the real video's frames 159 and 313)
        for k, other in (("ring", "little"), ("index", "middle"), ("middle", "ring"), ("little", "ring"),
                         ("middle", "index")):
            assert not _judge(seen, ax, side, k, tips[other], dirs[other] if use_dir else None), (k, other, use_dir)
    # the thumb is not judged (it lies across the palm), nor a tip near the palm centre (folded)
    assert _judge(seen, ax, side, "thumb", tips["little"])
    assert _judge(seen, ax, side, "index", PALM + np.array([-20.0, -10.0]))


def test_a_folded_finger_leaves_a_gap_its_neighbours_stay_right():
    ref, ax, side, tips, dirs = _setup()
    m, *_ = _hand(folded=("middle",))
    seen = oi.match(ref, PALM, 0.0, oi.valleys(m, (0, 0), 0.8 * WIDTH / 2), 0.7 * 62)
    assert seen[0] is not None and seen[3] is not None  # thumb|index and ring|little still there
    for use_dir in (False, True):
        for k in ("index", "ring", "little"):
            assert _judge(seen, ax, side, k, tips[k], dirs[k] if use_dir else None), (k, use_dir)
        assert not _judge(seen, ax, side, "ring", tips["little"], dirs["little"] if use_dir else None)


def test_turned_hand_matches_turned_valleys():
    # the whole drawing turned by 20 deg about the palm centre: the valleys turned with it match
    ref, ax, side, tips, dirs = _setup()
    m, *_ = _hand()
    M = cv2.getRotationMatrix2D(tuple(PALM), -20.0, 1.0)  # cv2: positive = counter-clockwise on screen
    mt = cv2.warpAffine(m, M, (400, 480), flags=cv2.INTER_NEAREST)
    found = oi.valleys(mt, (0, 0), 0.8 * WIDTH / 2)
    seen = oi.match(ref, PALM, 20.0, found, 0.7 * 62)
    assert sum(p is not None for p in seen) >= 3
    turn = lambda p: PALM + oi._turned(p - PALM, 20.0)
    for k in FIVE[1:]:
        assert oi.sector_ok(k, turn(tips[k]), PALM, seen, ax, 20.0, 0.9 * 62, 0.5 * WIDTH / 2)
    assert not oi.sector_ok("ring", turn(tips["little"]), PALM, seen, ax, 20.0, 0.9 * 62, 0.5 * WIDTH / 2)


def test_valleys_of_an_empty_or_tiny_mask():
    assert oi.valleys(np.zeros((20, 20), np.uint8)).shape == (0, 2)
    m = np.zeros((20, 20), np.uint8)
    m[5:8, 5:8] = 255
    assert oi.valleys(m, (0, 0), 1.0).shape == (0, 2)


def test_real_video_open_hand_fingers_in_their_sectors(real_video):
    from handmimic.vision.tracker import FingertipTracker, TrackerConfig

    cv2.setNumThreads(1)
    tr = FingertipTracker(TrackerConfig.from_dict({"method": "refined", "wall_outline_reacquire": True}))
    res = None
    for img in real_video(6):
        res = tr.update(img)
    assert res.state == "tracking"
    ref = tr._outline_ref
    assert all(v is not None for v in ref)  # the open hand at the start: four valleys
    palm = np.array(res.extra["palm"])
    seen = oi.frame_valleys(tr, img, palm)
    assert sum(p is not None for p in seen) >= 3
    pts = {k: np.array(res.points[k]) for k in ("index", "middle", "ring")}
    pts["little"] = np.array(res.extra["little"])
    near, margin = 0.9 * tr.hand.palm_radius, tr.hand.radius
    for k, p in pts.items():
        assert oi.sector_ok(k, p, palm, seen, tr._outline_axes, tr._turn_est, near, margin), k
    # the ring's filter on the little's tip, the index's on the middle's: outside
    assert not oi.sector_ok("ring", pts["little"], palm, seen, tr._outline_axes, tr._turn_est, near, margin)
    assert not oi.sector_ok("index", pts["middle"], palm, seen, tr._outline_axes, tr._turn_est, near, margin)
