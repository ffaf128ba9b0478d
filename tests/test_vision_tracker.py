"""The one-view tracker (paper §3.1-3.2) on constructed hands: init, tracking, loss and re-init."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.constructed import hand_image
from handmimic.vision.draw import annotate
from handmimic.vision.tracker import POINTS, TIPS, FingertipTracker, TrackerConfig


def _err(res, truth, k):
    p = res.points[k]
    return math.hypot(p[0] - truth[k][0], p[1] - truth[k][1])


def test_config_validation_and_yaml(tmp_path):
    with pytest.raises(HandmimicError, match="method"):
        TrackerConfig(method="magic")
    with pytest.raises(HandmimicError, match="unknown key"):
        TrackerConfig.from_dict({"windw_sigma": 3})
    with pytest.raises(HandmimicError, match="r_meas"):
        TrackerConfig(r_meas=0)
    p = tmp_path / "t.yaml"
    p.write_text("tracker:\n  method: paper\n  q_pos: 2.5\n")
    cfg = TrackerConfig.from_yaml(p)
    assert cfg.method == "paper" and cfg.q_pos == 2.5 and cfg.orientations == 4 and cfg.margin_r == 0.0
    assert TrackerConfig.from_dict(cfg.to_dict()) == cfg


def test_open_hand_initialises_with_tips_in_order():
    img, truth = hand_image(noise=3.0, rng=np.random.default_rng(1))
    tr = FingertipTracker()
    res = tr.update(img)
    assert res.state == "tracking"
    for k in TIPS:
        assert _err(res, truth, k) < 1.5, k
    assert res.radius == pytest.approx(np.median([truth["radius"][k] for k in ("index", "middle", "ring", "little")]),
                                       rel=0.15)
    assert res.scale > 150
    assert _err(res, truth, "wrist") < 0.4 * 50  # a palm radius is 50 px here


def test_no_hand_means_init():
    tr = FingertipTracker()
    res = tr.update(np.full((480, 640), 20, np.uint8))
    assert res.state == "init" and all(v is None for v in res.points.values())
    assert tr.predicted_windows() == {}


@pytest.mark.parametrize("method", ["paper", "refined"])
def test_tracks_a_moving_and_turning_hand(method):
    rng = np.random.default_rng(2)
    tr = FingertipTracker(TrackerConfig(method=method))
    errs = []
    for k in range(30):
        img, truth = hand_image(palm=(300 + 2.5 * k, 300 - 1.0 * k), angle_deg=0.4 * k, noise=4.0, rng=rng)
        if k:
            wins = tr.predicted_windows()
            # the next search windows contain the next tips
            for name in TIPS:
                x0, y0, x1, y1 = wins[name]
                assert x0 <= truth[name][0] < x1 and y0 <= truth[name][1] < y1
        res = tr.update(img)
        assert res.state == "tracking"
        errs += [_err(res, truth, n) for n in TIPS]
    # the paper's variant keeps one radius for all fingers (here 8 to 11 px): about a pixel off
    med, worst = (1.0, 2.5) if method == "refined" else (1.5, 3.5)
    assert np.median(errs) < med and max(errs) < worst


def test_a_folding_finger_is_followed_and_nothing_is_swapped():
    tr = FingertipTracker()
    for k in range(25):
        f = min(1.0, k / 15.0)
        img, truth = hand_image(flex={"index": 0.6 * f}, noise=2.0, rng=np.random.default_rng(k))
        res = tr.update(img)
        assert res.state == "tracking"
        # every reported tip is nearest to its own finger's truth
        for name in TIPS:
            d = {o: math.hypot(res.points[name][0] - truth[o][0], res.points[name][1] - truth[o][1])
                 for o in TIPS + ("little",)}
            assert min(d, key=d.get) == name
        assert _err(res, truth, "index") < 2.0


def test_loss_and_reinitialisation():
    """The hand leaves the view (state lost, points null) and comes back open (tracking again)."""
    tr = FingertipTracker(TrackerConfig(max_missed=5))
    states = []
    for k in range(50):
        if k < 10:
            img, truth = hand_image(palm=(320 + 3 * k, 300), noise=2.0, rng=np.random.default_rng(k))
        elif k < 30:  # the hand slides out of the image to the right, then is gone
            img, truth = hand_image(palm=(350 + 40 * (k - 9), 300), noise=2.0, rng=np.random.default_rng(k))
        else:
            img, truth = hand_image(palm=(250, 280), noise=2.0, rng=np.random.default_rng(k))
        res = tr.update(img)
        states.append(res.state)
        if res.state == "lost":
            assert all(res.points[p] is None for p in POINTS)
    assert states[:10] == ["tracking"] * 10
    assert "lost" in states[10:30]
    first_back = states.index("tracking", states.index("lost"))
    assert first_back <= 31
    assert all(s == "tracking" for s in states[first_back:])
    for name in TIPS:
        assert _err(res, truth, name) < 1.5


def test_annotate_draws_on_a_colour_copy():
    img, _ = hand_image()
    tr = FingertipTracker()
    tr.update(img)
    res = tr.update(img)
    out = annotate(img, res)
    assert out.shape == img.shape + (3,) and out.dtype == np.uint8
    assert np.any(out[..., 0] != out[..., 2])  # something coloured was drawn
    assert np.array_equal(img, hand_image()[0])  # the input is untouched


def test_a_plain_wall_is_recognised_and_the_hand_tracked():
    """Grey frames of a hand a little brighter than a mid-grey wall (not the paper's dark panel)."""
    rng = np.random.default_rng(5)
    tr = FingertipTracker()
    errs = []
    for k in range(10):
        img, truth = hand_image(palm=(300 + 2 * k, 300), bg=120, fg=185, noise=4.0, rng=rng)
        res = tr.update(img)
        assert res.state == "tracking"
        errs += [_err(res, truth, n) for n in TIPS]
    assert tr.bg.kind == "wall"
    assert np.median(errs) < 1.5


def test_skin_colour_on_a_wall():
    """BGR frames: the wall's chroma is the reference and the skin stands out from it."""
    import cv2

    grey, truth = hand_image(bg=0, fg=255, shade=False)
    m = grey.astype(np.float32)[..., None] / 255.0
    wall = np.array([125, 128, 130], np.float32)  # BGR, nearly neutral grey
    skin = np.array([120, 140, 190], np.float32)  # BGR: reddish, about as bright as the wall
    img = np.clip(wall * (1 - m) + skin * m + np.random.default_rng(0).normal(0, 2, m.shape), 0, 255).astype(np.uint8)
    assert abs(float(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)[int(truth["middle"][1]), int(truth["middle"][0])])
               - float(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)[5, 5])) < 30  # grey alone barely separates them
    tr = FingertipTracker()
    res = tr.update(img)
    assert res.state == "tracking" and tr.bg.kind == "wall" and tr.bg.chroma is not None
    for k in TIPS:
        assert _err(res, truth, k) < 2.0, k
