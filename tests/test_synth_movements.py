"""The 17 movements: start still in the initial pose, stay within eq. 6, end held, vary by seed."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.model import ALL_JOINTS, HandModel, HandParams, limit_violations
from handmimic.synth.movements import (
    DEFAULT_TOUR,
    EXTRA_MOVEMENTS,
    MOVEMENTS,
    make_tour,
    make_trajectory,
    movement_fingers,
)

ALL = MOVEMENTS + EXTRA_MOVEMENTS


def test_seventeen_movements():
    assert len(MOVEMENTS) == 17 and len(set(MOVEMENTS)) == 17
    assert movement_fingers("TIMR") == ("thumb", "index", "middle", "ring")
    assert "little" in movement_fingers("CH") and movement_fingers("OH") == ()


def _still(tr, n):
    j0, p0 = tr.joints[0], tr.poses[0]
    return all(tr.joints[i] == j0 and np.array_equal(tr.poses[i].R, p0.R) and np.array_equal(tr.poses[i].t, p0.t)
               for i in range(n))


@pytest.mark.parametrize("name", ALL)
@pytest.mark.parametrize("seed", [0, 7])
def test_starts_still_in_the_initial_pose_within_limits(name, seed):
    tr = make_trajectory(name, seed)
    assert tr.hold_frames >= 10 and _still(tr, tr.hold_frames)
    assert all(v == 0.0 for v in tr.joints[0].values()) and set(tr.joints[0]) == set(ALL_JOINTS)
    for j in tr.joints:
        assert not limit_violations(j), limit_violations(j)
    assert len(tr.poses) == len(tr.joints) == len(tr)
    # it ends in a held posture
    assert tr.joints[-1] == tr.joints[-2] and np.allclose(tr.poses[-1].t, tr.poses[-2].t)


@pytest.mark.parametrize("name", MOVEMENTS)
def test_final_posture_closes_exactly_the_named_fingers(name):
    tr = make_trajectory(name, seed=3)
    end = tr.joints[-1]
    closes = movement_fingers(name)
    for f in ("index", "middle", "ring"):
        if f in closes:
            assert 60 <= end[f"{f}_mcp_fe"] <= 85 and 80 <= end[f"{f}_pip_fe"] <= 105
            assert end[f"{f}_dip_fe"] == pytest.approx(2 / 3 * end[f"{f}_pip_fe"])
        else:
            assert end[f"{f}_mcp_fe"] == 0 and end[f"{f}_pip_fe"] == 0
    if "thumb" in closes:
        assert end["thumb_tm_fe"] >= 50 and end["thumb_mcp_fe"] >= 40 and end["thumb_ip_fe"] >= 35
    else:
        assert end["thumb_tm_fe"] == 0
    little = end["little_pip_fe"]
    if name == "CH":
        assert little >= 80
    elif "ring" in closes:
        assert 0 < little <= 0.25 * end["ring_pip_fe"]  # follows the ring finger a little, stays open
    else:
        assert little == 0


def test_closed_thumb_tip_lies_over_the_palm():
    tr = make_trajectory("T", seed=0)
    m = HandModel(tr.params)
    tip = m.points(tr.joints[-1])["thumb"]  # palm frame
    xs = [tr.params.fingers[f].root[0] for f in ("index", "little")]
    assert min(xs) - 5 < tip[0] < max(xs) + 5 and 0 < tip[1] < tr.params.palm_length and tip[2] > 0


def test_motion_is_smooth():
    tr = make_trajectory("TIMR", seed=1)
    q = np.array([[j[k] for k in ALL_JOINTS] for j in tr.joints])
    step = np.abs(np.diff(q, axis=0)).max()
    assert step < 12  # deg per frame at 30 fps
    acc = np.abs(np.diff(q, 2, axis=0)).max()
    assert acc < 3


def test_seeded_variation_ranges_and_determinism():
    a, b = make_trajectory("IM", 5), make_trajectory("IM", 5)
    assert a.joints == b.joints and all(np.array_equal(p.R, q.R) and np.array_equal(p.t, q.t) for p, q in zip(a.poses, b.poses))
    default_len = HandParams().fingers["middle"].lengths[0]
    scales, dists, bases = [], [], []
    for s in range(25):
        t = make_trajectory("IM", s)
        scales.append(t.params.fingers["middle"].lengths[0] / default_len)
        dists.append(t.distance_mm)
        bases.append(t.baseline_mm)
    assert 0.85 * 0.95 <= min(scales) and max(scales) <= 1.15 * 1.05 and np.ptp(scales) > 0.15
    assert 350 <= min(dists) and max(dists) <= 650 and np.ptp(dists) > 150
    for s in range(25):
        z = [p.t[2] for p in make_trajectory("TIMR", s).poses]
        assert 350 <= min(z) and max(z) <= 650
    assert 50 <= min(bases) and max(bases) <= 150 and np.ptp(bases) > 50
    assert make_trajectory("IM", 6).joints != a.joints
    # one seed is one person and one rig across movements
    assert make_trajectory("TI", 5).params.to_dict() == a.params.to_dict()
    assert make_trajectory("TI", 5).baseline_mm == a.baseline_mm


def test_wrist_drifts_after_the_still_start():
    tr = make_trajectory("I", seed=2)
    t = np.array([p.t for p in tr.poses])
    moved = np.linalg.norm(t - t[0], axis=1)
    assert moved[: tr.hold_frames].max() == 0 and 0 < moved.max() < 40


@pytest.mark.parametrize("n", [12, 20, 90])
def test_frames_option_sets_the_length(n):
    tr = make_trajectory("TI", 1, frames=n)
    assert len(tr) == n and tr.hold_frames >= 10 and _still(tr, tr.hold_frames)
    assert tr.joints[-1]["index_mcp_fe"] >= 60


def test_too_few_frames_and_unknown_names_are_errors():
    with pytest.raises(HandmimicError, match="frames"):
        make_trajectory("TI", 0, frames=5)
    with pytest.raises(HandmimicError, match="unknown movement"):
        make_trajectory("XY", 0)
    with pytest.raises(HandmimicError, match="tour"):
        make_tour(["CAL"], 0)


def test_cal_flexes_every_finger_once_and_reopens():
    tr = make_trajectory("CAL", 0)
    for f, key in (("thumb", "thumb_ip_fe"), ("index", "index_pip_fe"), ("middle", "middle_pip_fe"),
                   ("ring", "ring_pip_fe"), ("little", "little_pip_fe")):
        v = np.array([j[key] for j in tr.joints])
        assert v.max() > 30 and v[-1] == 0
        # one flexion: a single run of frames where it is bent
        bent = v > 1e-9
        assert np.count_nonzero(np.diff(bent.astype(int)) == 1) == 1, f
    assert all(v == 0 for v in tr.joints[-1].values())


def test_tour_runs_the_movements_in_a_row():
    tr = make_tour(["I", "CH"], seed=1)
    assert tr.hold_frames >= 10 and _still(tr, tr.hold_frames)
    idx = np.array([j["index_mcp_fe"] for j in tr.joints])
    lit = np.array([j["little_pip_fe"] for j in tr.joints])
    assert np.count_nonzero(np.diff((idx > 30).astype(int)) == 1) == 2  # closed twice
    assert lit.max() > 80  # the fist
    assert make_trajectory("TOUR", 1).info["tour"] == list(DEFAULT_TOUR)


def test_the_hand_stays_inside_both_views():
    from handmimic.synth.movements import trajectory_points
    from handmimic.synth.sequence import make_rig

    for seed in range(4):
        for name in ("TIMR", "CH", "T"):
            tr = make_trajectory(name, seed)
            rig = make_rig((640, 480), tr.baseline_mm, seed, distortion=True, principal_offset=True)
            P = np.array([list(p.values()) for p in trajectory_points(tr)]).reshape(-1, 3)
            for view in ("left", "right"):
                uv = rig.project(P, view)
                assert uv.min() > 25 and uv[:, 0].max() < 640 - 25 and uv[:, 1].max() < 480 - 25, (seed, name, view)


def test_out_leaves_both_views_and_comes_back_to_the_initial_pose():
    from handmimic.synth.movements import trajectory_points
    from handmimic.synth.render import StereoRenderer
    from handmimic.synth.sequence import make_rig

    tr = make_trajectory("OUT", seed=2)
    rig = make_rig((160, 120), tr.baseline_mm, 2)
    seen = []
    for p in trajectory_points(tr):
        P = np.array(list(p.values()))
        seen.append(any(np.any((uv[:, 0] >= 0) & (uv[:, 0] < 160) & (uv[:, 1] >= 0) & (uv[:, 1] < 120))
                        for uv in (rig.project(P, "left"), rig.project(P, "right"))))
    seen = np.array(seen)
    assert seen[0] and seen[-1] and not seen.all()
    away = np.nonzero(~seen)[0]
    with StereoRenderer(rig, tr.params) as r:
        left, right = r.render(tr.joints[away[len(away) // 2]], tr.poses[away[len(away) // 2]])
    assert left.max() == 0 and right.max() == 0  # nothing of the hand or the forearm in view
    back = away.max() + 1
    # back in the initial pose, held still for >= 10 frames before the fingers move again
    still = [i for i in range(back, len(tr)) if all(v == 0 for v in tr.joints[i].values())
             and np.allclose(tr.poses[i].t, tr.poses[0].t) and np.allclose(tr.poses[i].R, tr.poses[0].R)]
    assert len(still) >= 10
    assert tr.joints[-1]["index_mcp_fe"] >= 60 and tr.joints[-1]["ring_mcp_fe"] == 0
