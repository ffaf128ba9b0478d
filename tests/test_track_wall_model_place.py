"""A lost finger reported where the hand model puts it from the held tips (``wall_model_place``,
:mod:`handmimic.vision.wall_model_place`): constructed hands (the open hand at set-up, held
tips turned and curled, the mask's outline given by a patched ray cast) and the real video's
closing fist (frames 600-620: middle and ring lost with the key off, reported on the fist with
it on, the filters' own path the same either way)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_model_place as wmp
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS, FingertipTracker

PALM = np.array([300.0, 300.0])
# an open right hand, palm toward the camera (image coordinates, y down): thumb..little
OPEN = {"thumb": (60.0, -20.0), "index": (35.0, -90.0), "middle": (5.0, -100.0),
        "ring": (-25.0, -92.0), "little": (-55.0, -70.0)}


def _rot(v, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _tracker(**over):
    hand = SimpleNamespace(tips={k: PALM + np.array(v) for k, v in OPEN.items()}, palm_centre=PALM.copy(),
                           radius=8.0, palm_radius=40.0)
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_model_place": True, "wall_model_place_thumb": True,
                                                        **over}), hand=hand,
                           _on_hand=lambda image, p, r: True, _turn_est=0.0, _shape=(600, 600))


@pytest.fixture
def reach(monkeypatch):
    """The mask's outline along each ray: ``reach["px"]`` px from the palm centre (far by default)."""
    box = {"px": 1e4}
    monkeypatch.setattr(wmp, "ray_reach", lambda tr, image, palm, dirs, far: (np.full(len(dirs), box["px"]), None, None))
    return box


def _held(turn=0.0, curl=1.0, names=("thumb", "index", "middle", "little"), centre=PALM):
    return {k: centre + curl ** (k != "thumb") * _rot(OPEN[k], turn) for k in names}


def test_a_lost_ring_goes_where_the_turned_open_hand_has_it(reach):
    tr = _tracker()
    centre = PALM + np.array([40.0, 15.0])  # the hand moved and turned 12 deg
    got = wmp.place(tr, None, centre, _held(12.0, centre=centre))
    want = centre + _rot(OPEN["ring"], 12.0)
    assert set(got) == {"ring"}
    assert np.hypot(*(np.array(got["ring"]) - want)) < 1.0


def test_a_curled_hand_places_the_lost_finger_curled_too(reach):
    tr = _tracker()
    got = wmp.place(tr, None, PALM, _held(0.0, curl=0.5, names=("thumb", "index", "little")))
    assert set(got) == {"middle", "ring"}
    for k in got:  # half the open distance, at the open angle
        d = np.array(got[k]) - PALM
        assert np.linalg.norm(d) == pytest.approx(0.5 * np.linalg.norm(OPEN[k]), rel=0.02)
        assert abs(math.degrees(math.atan2(d[1], d[0]) - math.atan2(OPEN[k][1], OPEN[k][0]))) < 1.0


def test_a_point_beyond_the_outline_is_pulled_inside_it(reach):
    tr = _tracker()
    reach["px"] = 50.0  # the fist's outline, 50 px from the palm centre
    got = wmp.place(tr, None, PALM, _held())
    assert np.linalg.norm(np.array(got["ring"]) - PALM) == pytest.approx(50.0 - 0.6 * 8.0)
    reach["px"] = 0.3 * 40.0  # the ray leaves the hand at once: nothing placed
    assert wmp.place(tr, None, PALM, _held()) == {}


def test_held_points_out_of_order_place_nothing(reach):
    held = _held()
    held["index"], held["little"] = held["little"], held["index"]  # a side view's stacked fingers
    assert wmp.place(_tracker(), None, PALM, held) == {}
    assert set(wmp.place(_tracker(wall_model_place_order=False), None, PALM, held)) == {"ring"}


def test_too_few_held_points_on_the_hand_place_nothing(reach):
    tr = _tracker()
    assert wmp.place(tr, None, PALM, _held(names=("middle",))) == {}
    tr._on_hand = lambda image, p, r: p[0] > PALM[0] + 20  # only the thumb and index lie on the mask
    got = wmp.place(tr, None, PALM, _held(names=("thumb", "index", "little")))
    assert set(got) == {"middle", "ring"}  # placed from index and thumb, not the drifted little


def test_wall_model_place_never_runs_off_a_saturation_wall():
    tr = FingertipTracker(TrackerConfig.from_dict({"wall_model_place": True}))
    tr.bg = type("B", (), {"kind": "dark", "skin": None})()
    assert not tr._sat_wall


@pytest.mark.parametrize("bad", [{"wall_model_place_min_held": 0}, {"wall_model_place_max_ratio": 0.0},
                                 {"wall_model_place_inset": -1.0}])
def test_wall_model_place_keys_are_validated(bad):
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict(bad)


@pytest.fixture(scope="module")
def fist_frames(shared_data):
    """Frames 550-620 of the real video (BGR): the hand edge-on, open again, closing to a fist."""
    video = shared_data / "dexretargeting_real_hand" / "human_hand_video.mp4"
    if not video.is_file():
        pytest.skip("the dexretargeting real-hand video is absent")
    cap = cv2.VideoCapture(str(video))
    out, i = [], 0
    while True:
        ok, f = cap.read()
        if not ok:
            break
        if i >= 550:
            out.append(f)
        i += 1
    cap.release()
    assert len(out) == 71
    return out


def _run(frames, on):
    tr = FingertipTracker(TrackerConfig.from_dict({"wall_model_place": on}))
    out = []
    for f in frames:
        res = tr.update(f)
        out.append((res.state, dict(res.points), {k: not tr.finger_lost.get(k, False) for k in TIPS},
                    res.extra.get("placed", [])))
    return tr, out


def test_the_closing_fists_lost_fingers_are_placed_on_the_fist(fist_frames):
    assert TrackerConfig().wall_model_place and not TrackerConfig().wall_model_place_thumb  # the defaults
    _, off = _run(fist_frames, False)
    tr, on = _run(fist_frames, True)
    assert tr.bg.kind == "wall" and tr.bg.skin == "sat"
    fist = [i for i in range(57, 71) if off[i][0] == "tracking"]  # frames 607-620
    lost = [i for i in fist if any(off[i][1][k] is None for k in ("middle", "ring"))]
    assert len(lost) >= 10  # the episode the key is for
    missing = placed_n = 0
    for i in lost:
        state, pts, held, placed = on[i]
        for k in ("middle", "ring"):
            if off[i][1][k] is None:
                assert not held[k]  # its filter stays lost
                if k not in placed:
                    missing += 1
                    continue
                placed_n += 1
                p = np.array(pts[k])
                # on the fist (700-850 x 200-320 px in the stills), on the little finger's side of the index
                assert 700 < p[0] < 850 and 200 < p[1] < 320, (550 + i, k, p)
                assert p[0] < pts["index"][0] + 5, (550 + i, k, p)
    assert placed_n >= 15 and missing <= 2, (placed_n, missing)
    # the same path: every held filter's point equal with the key on or off
    for (s0, p0, h0, _), (s1, p1, h1, pl) in zip(off, on):
        assert s0 == s1 and h0 == h1
        for k in TIPS:
            if p0[k] is not None:
                assert np.allclose(p0[k], p1[k], atol=1e-6)
            elif p1[k] is not None:
                assert k in pl


def test_a_point_out_of_order_around_the_wrist_is_not_placed(reach):
    # curled in toward the palm centre: between middle and little around the palm centre, beyond
    # the little finger seen from a wrist far below and to the thumb's side
    held = _held(names=("thumb", "index", "middle", "little"))
    reach["px"] = 40.0
    wrist = PALM + np.array([150.0, 60.0])
    assert set(wmp.place(_tracker(wall_model_place_wrist_order=False), None, PALM, held, wrist)) == {"ring"}
    assert wmp.place(_tracker(), None, PALM, held, wrist) == {}
    assert set(wmp.place(_tracker(), None, PALM, held, PALM + np.array([0.0, 80.0]))) == {"ring"}


def test_the_thumb_is_placed_only_with_its_key(reach):
    held = _held(names=("index", "middle", "ring", "little"))
    assert set(wmp.place(_tracker(), None, PALM, held)) == {"thumb"}
    assert wmp.place(_tracker(wall_model_place_thumb=False), None, PALM, held) == {}


def test_the_wrist_order_counts_every_reported_point(reach):
    # middle and ring reported off the mask still count for the wrist-order guard (the view reports them)
    tr = _tracker(wall_model_place_min_held=1)
    tr._on_hand = lambda image, p, r: p[1] > PALM[1] - 85  # only the thumb's tip lies on the mask
    held = _held(names=("thumb", "index", "middle", "ring"))
    del held["index"]
    reach["px"] = 30.0  # the index curled in close to the palm centre
    wrist = PALM + np.array([150.0, 60.0])  # far to the thumb's side: the index beyond the middle
    assert wmp.place(tr, None, PALM, held, wrist) == {}
    assert set(wmp.place(tr, None, PALM, held, PALM + np.array([0.0, 80.0]))) == {"index"}
