"""IKConfig.fold_stereo_track_miss_mm: the two-view fold search's miss factor on the fold prior read from
the rays through the TRACKERS' OWN points (``HandSolver.fold_track_rays``), not from the matched rays the
search is given (which meet by construction: the matcher puts the right point on the left's epipolar line)."""
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from test_ik_fold_relax import TARGET, _scene, _solver
from test_ik_fold_stereo import RIGHT_C, _unit


def _err(r, mcp, pip):
    return max(abs(r.joints["index_mcp_fe"] - mcp), abs(r.joints["index_pip_fe"] - pip))


def _case(disparity_mm, track_off_mm, mcp=TARGET[0], pip=TARGET[1]):
    """The folded index with its left ray through the true tip and its matched right ray through the tip
    moved ``disparity_mm`` along the baseline (a disparity error: the two given rays meet); the right
    tracker's own ray through that point moved ``track_off_mm`` across the baseline (off the epipolar
    line: the trackers' rays miss by about that much)."""
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (disparity_mm, 0.0, 0.0), left_off=False)
    seen = tip + np.array([disparity_mm, track_off_mm, 0.0])
    track = {"index": {"left": rays["index"]["left"], "right": (RIGHT_C, _unit(seen - RIGHT_C))}}
    return model, pose, cal, xyz, rays, track


def _solve(case, track=True, **kw):
    model, pose, cal, xyz, rays, tr = case
    s = _solver(cal, model, pose, **kw)
    if track:
        s.fold_track_rays = tr
    return s, s.solve(xyz, rays=rays, depth_doubt={"index"})


def test_the_key_is_checked():
    assert IKConfig().fold_stereo_track_miss_mm is None  # off by default
    assert IKConfig.from_dict({"fold_stereo_track_miss_mm": 1.5}).fold_stereo_track_miss_mm == 1.5
    for bad in (0.0, -1.0, "x", True, 2e3):
        with pytest.raises(HandmimicError, match="fold_stereo_track_miss_mm"):
            IKConfig(fold_stereo_track_miss_mm=bad)


def test_the_factor_reads_the_trackers_rays():
    model, pose, cal, *_ = _case(0.0, 0.0)
    s = HandSolver(cal, IKConfig(fold_stereo_track_miss_mm=2.0))
    meet = {"left": ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), "right": ((50.0, 0.0, 0.0), (-0.6, 0.0, 0.8))}
    skew = {"left": ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), "right": ((50.0, 0.0, 0.0), (0.0, 0.6, 0.8))}
    assert s._fold_miss_weight(meet, "index") == pytest.approx(1.0)  # no trackers' rays: the given ones meet
    s.fold_track_rays = {"index": skew}
    assert s._track_miss("index") == pytest.approx(50.0)
    assert s._fold_miss_weight(meet, "index") == pytest.approx(1.0 + (50.0 / 2.0) ** 2)
    assert s._fold_miss_weight(meet, "middle") == pytest.approx(1.0)  # another finger: its given rays
    assert s._fold_miss_weight(skew) == pytest.approx(1.0 + (50.0 / 1.5) ** 2)  # no finger: fold_stereo_miss_mm


def test_a_disparity_error_the_trackers_rays_show_leans_on_the_prior():
    # the matched rays meet 5 mm off the tip along the baseline (its depth wrong), the right tracker's own
    # point was 2.5 mm (~3 px) off the epipolar line: with the key the prior (the truth here) weighs more
    # (3.3 -> 0.7 deg)
    case = _case(5.0, 2.5)
    _, off = _solve(case, fold_stereo_track_miss_mm=None)
    _, on = _solve(case, fold_stereo_track_miss_mm=1.5)
    assert _err(off, *TARGET) > 2.5
    assert _err(on, *TARGET) < 0.5 * _err(off, *TARGET)


def test_rays_that_meet_or_no_trackers_rays_keep_the_answer():
    # the trackers' rays meet (the given ones too): factor 1 either way, the same solve bit for bit; no
    # trackers' rays at all: the given rays' factor (fold_stereo_miss_mm), the same solve
    for case, track in ((_case(2.0, 0.0), True), (_case(2.0, 3.0), False)):
        _, off = _solve(case, track, fold_stereo_track_miss_mm=None)
        _, on = _solve(case, track, fold_stereo_track_miss_mm=1.5)
        for n in ("index_mcp_fe", "index_pip_fe", "index_mcp_aa"):
            assert on.joints[n] == off.joints[n]


def test_exact_rays_of_a_half_folded_finger_are_unchanged():
    # the trackers' rays through the true tip of a finger far from the prior's target (MCP 45 / PIP 60):
    # they meet, so the key leaves the search's answer (session 23's unit-test lesson)
    case = _case(0.0, 0.0, 45.0, 60.0)
    _, off = _solve(case, fold_stereo_track_miss_mm=None)
    _, on = _solve(case, fold_stereo_track_miss_mm=1.5)
    assert on.joints["index_mcp_fe"] == off.joints["index_mcp_fe"]
    assert on.joints["index_pip_fe"] == off.joints["index_pip_fe"]


def test_the_relax_fits_the_trackers_rays_with_its_key():
    # IKConfig.fold_relax_track_rays: the given (matched) pair points 4 mm off the tip across the baseline
    # in both views (the left tracker's error, which the matcher's snap hands to the right ray too); the
    # right tracker's own ray passes through the true tip. The relax (w 0.2, acting: the trackers' rays miss
    # by > 0.5 mm) on the trackers' rays ends nearer the tip than on the given ones.
    with pytest.raises(HandmimicError, match="fold_relax_track_rays"):
        IKConfig(fold_relax_track_rays="yes")
    assert IKConfig().fold_relax_track_rays is False
    mcp, pip = 70.0, 90.0
    model, pose, cal, xyz, rays, tip = _scene(mcp, pip, (0.0, 4.0, 0.0))
    track = {"index": {"left": rays["index"]["left"], "right": (RIGHT_C, _unit(tip - RIGHT_C))}}
    case = (model, pose, cal, xyz, rays, track)
    s, given = _solve(case, fold_relax_w=0.2, fold_relax_miss_mm=0.5)
    assert s._track_miss("index") > 1.0
    _, own = _solve(case, fold_relax_w=0.2, fold_relax_miss_mm=0.5, fold_relax_track_rays=True)
    d = lambda r: float(np.linalg.norm(r.ray_tips["index"][1] - tip))  # noqa: E731
    assert d(own) < d(given) - 0.5
