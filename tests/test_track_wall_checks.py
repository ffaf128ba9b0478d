"""The open-hand re-checks on a colour wall (``wall_open_check_every``, ``wall_reinit_check_every``):
the keys are validated, used only on a wall segmented by saturation with ``refined``, and the
tracker on the real video looks for the open hand at least that often while it tracks."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.tracker import FingertipTracker, TrackerConfig


def _disc_scene(rng):
    """A reddish disc (skin) on a near-neutral wall; BGR uint8 (no open hand: the tracker stays in init)."""
    h, w = 120, 160
    yy, xx = np.mgrid[:h, :w]
    m = ((xx - 80) ** 2 + (yy - 60) ** 2 <= 30 ** 2).astype(np.float32)[..., None]
    wall = np.array([128, 130, 132], np.float32)
    skin = np.array([95, 115, 165], np.float32)
    return np.clip(wall * (1 - m) + skin * m + rng.normal(0, 2, (h, w, 3)), 0, 255).astype(np.uint8)


def test_wall_check_keys_are_validated():
    for key in ("wall_open_check_every", "wall_reinit_check_every"):
        with pytest.raises(HandmimicError, match=key):
            TrackerConfig.from_dict({key: -1})


@pytest.mark.parametrize("method,colour,expect", [
    ("refined", True, (2, 8)),    # a colour wall segmented by saturation: the wall keys
    ("paper", True, (5, 15)),     # the paper's method keeps its own
    ("refined", False, (5, 15)),  # a grey wall (no saturation map)
])
def test_wall_check_periods_apply_on_a_saturation_wall_only(method, colour, expect):
    img = _disc_scene(np.random.default_rng(0))
    if not colour:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    tr = FingertipTracker(TrackerConfig.from_dict({"method": method, "background": "wall"}))
    tr.update(img)
    assert tr.bg.kind == "wall"
    assert tr._check_periods() == expect
    # 0 falls back to the general keys
    tr.cfg = TrackerConfig.from_dict({"method": method, "background": "wall", "wall_open_check_every": 0,
                                      "wall_reinit_check_every": 0, "open_check_every": 11})
    assert tr._check_periods() == (5, 11)


@pytest.mark.parametrize("every", [8, 20])
def test_real_video_is_rechecked_that_often(real_run, every):
    """While tracking the real video's first 100 frames the open hand is looked for at least
    every ``wall_open_check_every`` frames (sooner while a tip is lost, or on a restart)."""
    run = real_run({"wall_open_check_every": every}, 100)
    checks, tracking = [], 0
    for r in run:
        if r.tracker_state == "tracking":
            tracking += 1
            checks.append(r.last_open_check)
    assert run[-1].bg_skin == "sat" and tracking > 80
    gaps = np.diff(sorted(set(checks)))
    assert gaps.size >= 100 // every - 2 and gaps.max() <= every


def test_flex_check_flags_a_tip_on_a_shorter_neighbour(bench_tracker):
    """real_swap_checks' ``flex_far``: a folded ring finger whose tracked point stays at 0.8 of
    its open reach (on the little finger's tip, as on the real video's frames 159-173) is flagged
    with the default 0.7 and was not with 0.85; its true folded place (0.47) is not flagged."""
    B = bench_tracker
    n = 40
    J = np.zeros((n, 21, 3))
    ang = {"thumb": 50.0, "index": 18.0, "middle": 0.0, "ring": -15.0}
    for k, a in ang.items():
        rr = np.full(n, 0.15)
        if k == "ring":
            rr[20:] = 0.07  # folds from frame 20
        J[:, B.TRUTH_TIP[k], 1] = rr * np.sin(np.radians(a))
        J[:, B.TRUTH_TIP[k], 2] = rr * np.cos(np.radians(a))

    def track(ring_scale):
        out = []
        for t in range(n):
            d = {"wrist": (500.0, 500.0)}
            for k in ("thumb", "index", "middle", "ring"):
                y, z = J[t, B.TRUTH_TIP[k], 1], J[t, B.TRUTH_TIP[k], 2]
                if k == "ring" and t >= 20 and ring_scale is not None:
                    y, z = ring_scale * J[0, B.TRUTH_TIP[k], 1], ring_scale * J[0, B.TRUTH_TIP[k], 2]
                d[k] = (500.0 - 2000 * y, 500.0 - 2000 * z)
            out.append(d)
        return out

    on_little = track(0.8)
    assert B.real_swap_checks(on_little, J)["flex_wrong_tips"] == {"ring": n - 20}
    assert B.real_swap_checks(on_little, J, flex_far=0.85)["flex_wrong_frames"] == 0
    assert B.real_swap_checks(track(None), J)["flex_wrong_frames"] == 0
