"""vision/wall_tip_profile.py (``PipelineConfig.grey_wall_tip_profile``): a noisy grey wall's fingertips
placed from the raw frame's averaged profiles. A constructed upright finger on the 140 wall whose lit
side's shading crosses the wall's level one pixel inside its dark rim (the profile of OH s3's middle tip)."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.pipeline import PipelineConfig
from handmimic.vision import wall_tip_profile as W
from handmimic.vision.tracker import ViewResult

TIP = (60.3, 40.6)  # px: the cap's centre, the tip's point
R = 8.4  # px: the finger's half-width (the tracker's radius here)


def finger_frame(cx=TIP[0], cy=TIP[1], r=R, noise=0.0, seed=0, second=None, size=(120, 100), s=4):
    """uint8 (H, W): an upright finger (a bar of half-width r below a disc of radius r centred on the tip's
    point) on a 140 wall, rendered at s x s samples a pixel; ``second``: another one's cx; seeded noise."""
    h, w = size
    ys, xs = np.mgrid[0:h * s, 0:w * s]
    u = (xs + 0.5) / s - 0.5
    v = (ys + 0.5) / s - 0.5
    img = np.full((h * s, w * s), 140.0)
    for c in [cx] + ([second] if second is not None else []):
        dx, dy = u - c, v - cy
        rad = np.where(dy < 0, np.hypot(dx, dy), np.abs(dx)) / r
        q = np.clip(rad, 0, 1) * np.sign(dx)
        g = 186 - 40 * q ** 2 - 50 * np.maximum(0, q) ** 3  # the far (+u) side darker
        g = g - 90 * np.clip((np.abs(q) - 0.8) / 0.2, 0, 1) ** 2  # the silhouette rim
        img = np.where((rad <= 1.0) & (v < 90), g, img)
    small = img.reshape(h, s, w, s).mean(axis=(1, 3))
    if noise > 0:
        small = small + np.random.default_rng(seed).normal(0.0, noise, small.shape)
    return np.clip(np.round(small), 0, 255).astype(np.uint8)


def test_the_lit_side_is_at_the_wall_level():
    row = finger_frame()[46, 48:74].astype(int)
    assert row[4] < 125 and abs(row[5] - 140) <= 4  # a dark rim pixel, then the wall's grey inside it


def test_tip_near_the_truth_and_the_same_under_noise():
    start = np.array([61.2, 41.6])  # a tracker point ~1 px off
    clean = W.tip_point(W.departure(finger_frame()), start, (0.0, -1.0), R, 0.15, 0.0)
    assert clean is not None
    uv, width = clean
    assert abs(uv[0] - TIP[0]) < 0.4 and abs(uv[1] - TIP[1]) < 0.7
    assert abs(width - 2 * R) < 2.5
    for seed in range(4):
        got = W.tip_point(W.departure(finger_frame(noise=8.0, seed=seed)), start, (0.0, -1.0), R, 0.15, 8.0)
        assert got is not None
        assert np.hypot(*(got[0] - uv)) < 0.45, seed


def test_independent_of_the_start_across():
    dep = W.departure(finger_frame())
    a = W.tip_point(dep, np.array([59.5, 41.0]), (0.0, -1.0), R)
    b = W.tip_point(dep, np.array([61.5, 41.0]), (0.0, -1.0), R)
    assert a is not None and b is not None
    assert abs(a[0][0] - b[0][0]) < 0.15


@pytest.mark.parametrize("deg, tol", [(3.0, 0.8), (8.0, 1.6)])
def test_a_direction_off_by_a_few_degrees(deg, tol):
    # the profiles lie ~0.9 radii behind the point: a direction off by a moves the point ~0.9 r sin a across
    dep = W.departure(finger_frame())
    d = np.array([np.sin(np.radians(deg)), -np.cos(np.radians(deg))])
    got = W.tip_point(dep, np.array([61.0, 41.0]), d, R)
    assert got is not None and np.hypot(got[0][0] - TIP[0], got[0][1] - TIP[1]) < tol


def test_refused_beside_another_finger_and_on_bad_input():
    start = np.array([61.0, 41.0])
    assert W.tip_point(W.departure(finger_frame(second=TIP[0] + 19.0)), start, (0.0, -1.0), R) is None
    dep = W.departure(finger_frame())
    assert W.tip_point(dep, start, (0.0, 0.0), R) is None
    assert W.tip_point(dep, start, (0.0, -1.0), 0.0) is None
    assert W.tip_point(dep, np.array([40.0, 41.0]), (0.0, -1.0), R) is None  # 20 px off: moves too far
    flat = np.zeros((120, 100), np.float32)  # no hand: no edge
    assert W.tip_point(flat, start, (0.0, -1.0), R) is None


class _Trk:
    def __init__(self, folded=None):
        self.folded = folded or {}
        self.dirs = {k: np.array([0.0, -1.0]) for k in ("thumb", "index", "middle", "ring")}


def _result(measured=True):
    pts = {"thumb": None, "index": (61.2, 41.6), "middle": None, "ring": None, "wrist": (60.0, 100.0)}
    return ViewResult(3, "tracking", pts, measured={k: measured for k in pts}, radius=R)


def test_view_moves_a_measured_tip_on_a_noisy_view_only():
    W.CALLS[0] = 0
    tp = W.TipProfile(0.15)
    res = _result()
    before = res.points
    tp(finger_frame(noise=8.0, seed=1), res, _Trk())
    assert tp.noise > 5.0 and W.CALLS[0] == 1
    assert res.points is not before and before["index"] == (61.2, 41.6)  # a new dict: the tracker's own is kept
    assert abs(res.points["index"][0] - TIP[0]) < 0.5
    assert res.points["wrist"] == (60.0, 100.0)
    clean = W.TipProfile(0.15)
    res2 = _result()
    clean(finger_frame(), res2, _Trk())  # the first frame noise-free: never acts
    clean(finger_frame(noise=8.0, seed=2), res2, _Trk())
    assert clean.noise == 0.0 and res2.points["index"] == (61.2, 41.6) and W.CALLS[0] == 1


def test_view_leaves_folded_and_unmeasured_tips():
    g = finger_frame(noise=8.0, seed=1)
    res = _result(measured=False)
    W.TipProfile(0.15)(g, res, _Trk())
    assert res.points["index"] == (61.2, 41.6)
    res = _result()
    W.TipProfile(0.15)(g, res, _Trk(folded={"index": True}))
    assert res.points["index"] == (61.2, 41.6)


def test_config_key():
    assert PipelineConfig().grey_wall_tip_profile is None
    c = PipelineConfig.from_dict({"grey_wall_tip_profile": 0.15, "grey_wall_tip_profile_thumb": True})
    assert c.grey_wall_tip_profile == 0.15 and c.grey_wall_tip_profile_thumb
    with pytest.raises((ValueError, HandmimicError)):
        PipelineConfig.from_dict({"grey_wall_tip_profile": 1.5})
    with pytest.raises((ValueError, HandmimicError)):
        PipelineConfig(grey_wall_tip_profile_level=-1.0)


def test_the_thumb_only_with_its_flag():
    g = finger_frame(noise=8.0, seed=3)
    for thumb, moved in ((False, False), (True, True)):
        res = _result()
        res.points = {**res.points, "thumb": res.points["index"], "index": None}
        W.TipProfile(0.15, thumb=thumb)(g, res, _Trk())
        assert (res.points["thumb"] != (61.2, 41.6)) == moved


def test_an_absolute_level():
    # the side edges at 8 grey levels instead of a fraction of the peak: the same tip within 0.5 px
    dep = W.departure(finger_frame())
    a = W.tip_point(dep, np.array([61.0, 41.0]), (0.0, -1.0), R, 0.15)
    b = W.tip_point(dep, np.array([61.0, 41.0]), (0.0, -1.0), R, 0.0, level=8.0)
    assert a is not None and b is not None and np.hypot(*(a[0] - b[0])) < 0.5
    assert W.tip_point(dep, np.array([61.0, 41.0]), (0.0, -1.0), R, 0.0, level=200.0) is None  # above every peak
    with pytest.raises((ValueError, HandmimicError)):
        PipelineConfig.from_dict({"grey_wall_tip_profile": 0.0})  # no level: no edge


def test_still_runs_average_the_estimates():
    tp = W.TipProfile(0.15, still=12)
    a, b, c = np.array([10.0, 20.0]), np.array([10.6, 20.0]), np.array([10.3, 20.3])
    assert np.allclose(tp._still_mean("index", a), a)
    assert np.allclose(tp._still_mean("index", b), b)  # two in the run: not yet averaged
    assert np.allclose(tp._still_mean("index", c), (a + b + c) / 3)
    far = np.array([14.0, 20.0])  # moved: a new run, the estimate itself
    assert np.allclose(tp._still_mean("index", far), far) and len(tp.runs["index"]) == 1
    for k in range(20):  # the run keeps the last 12
        tp._still_mean("index", far + 0.01 * k)
    assert len(tp.runs["index"]) == 12
    # noisy frames of a still finger: the reported points' spread shrinks
    one, avg = [], []
    t1, t2 = W.TipProfile(0.15), W.TipProfile(0.15, still=12)
    for seed in range(10):
        g = finger_frame(noise=8.0, seed=10 + seed)
        r1, r2 = _result(), _result()
        t1(g, r1, _Trk())
        t2(g, r2, _Trk())
        one.append(r1.points["index"])
        avg.append(r2.points["index"])
    assert np.std(np.array(avg)[5:], axis=0).max() < 0.7 * np.std(np.array(one)[5:], axis=0).max()
    with pytest.raises((ValueError, HandmimicError)):
        PipelineConfig(grey_wall_tip_profile_still=1)


def test_across_only_keeps_the_place_along():
    dep = W.departure(finger_frame())
    start = np.array([61.2, 43.0])  # 2.4 px behind the truth along the finger
    both = W.tip_point(dep, start, (0.0, -1.0), R)
    across = W.tip_point(dep, start, (0.0, -1.0), R, along=False)
    assert both is not None and across is not None
    assert abs(across[0][1] - 43.0) < 1e-9 and abs(across[0][0] - both[0][0]) < 0.2
    assert abs(both[0][1] - TIP[1]) < 0.7
