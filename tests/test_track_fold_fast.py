"""Fast folds (issue #3): a finger that folds in a few frames loses its tip point mid-fold (the
tip turns toward the camera, no semicircle is left); ``refined`` (the default) finds it again at
the folded end, keeps the neighbours it passes, and measures the palm centre steadily while
fingers fold over the palm. Seeded renders of the 17-movement generator, noise-free, without
anti-aliasing (faster); truth from truth.jsonl."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


def _render(tmp_path_factory, movement, seed, mono=True):
    from handmimic.synth.sequence import generate_sequence
    out = tmp_path_factory.mktemp("fastfold") / f"{movement}_s{seed}"
    return generate_sequence(movement, seed, out, mono=mono, antialias=0, progress=False)


@pytest.fixture(scope="module")
def ring_fold(tmp_path_factory):
    return _render(tmp_path_factory, "R", 0)  # the ring tip is lost at frame ~33, folded at 45-65


@pytest.fixture(scope="module")
def middle_fold_stereo(tmp_path_factory):
    return _render(tmp_path_factory, "M", 0, mono=False)  # right view: the middle tip passes the ring's


@pytest.fixture(scope="module")
def two_fold(tmp_path_factory):
    return _render(tmp_path_factory, "IM", 1)


def _run(path, cfg: TrackerConfig | None = None, view: str = "left"):
    """Per frame: (ViewResult, truth record) of one view."""
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    out = []
    for fr, t in zip(seq, seq.truth):
        out.append((tr.update(getattr(fr, view)), t))
    return out


def _err(res, t, name, view="left") -> float:
    p, q = res.points.get(name), t["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_new_fold_keys_validated():
    cfg = TrackerConfig()
    assert cfg.palm_match_on and cfg.pass_check_on and cfg.fold_band and cfg.fold_lost_band
    paper = TrackerConfig(method="paper")
    assert not (paper.palm_match_on or paper.pass_check_on or paper.fold_on)
    for bad in ({"fold_lost_bottom": 2.0, "fold_lost_top": 1.0}, {"fold_min_contrast_frac": 1.0},
                {"fold_settle_r": -1.0}, {"pass_dist_r": 0.0}, {"palm_search_r": 0.0}):
        with pytest.raises(Exception):
            TrackerConfig(**bad)


def test_lost_ring_is_found_again_at_the_folded_end(ring_fold):
    run = _run(ring_fold)
    # mid-fold the point goes (the tip turns toward the camera) ...
    assert any(res.points["ring"] is None for res, _ in run[30:40])
    # ... and the folded tip is held from the end of the fold to the last frame
    errs = [_err(res, t, "ring") for res, t in run[50:]]
    assert max(errs) < 4.0
    res, t = run[-1]
    assert res.state == "tracking"
    assert all(_err(res, t, k) < 3.0 for k in ("thumb", "index", "middle"))  # neighbours kept


def test_lost_ring_at_the_old_fixed_height_is_never_found(ring_fold):
    # the lost search at fold_palm_r above the palm centre only (the previous default): the ring's
    # folded tip, two tip radii lower, is not found as a dark end (fold_bright, the bright ends
    # also looked for now, finds it there too)
    res, t = _run(ring_fold, TrackerConfig(fold_lost_band=False, fold_bright=False))[-1]
    assert _err(res, t, "ring") > 15.0


def test_palm_centre_is_steady_while_a_finger_folds_over_it(ring_fold):
    # frames 45-65: the hand holds still (truth wrist moves < 1 px); the palm centre must too
    def spread(cfg):
        pts = np.array([res.extra["palm"] for res, _ in _run(ring_fold, cfg)[45:66]])
        return float(np.ptp(pts[:, 1]))
    assert spread(None) < 3.0
    assert spread(TrackerConfig(palm_match=False)) > 10.0  # the distance-transform plateau wandered


def test_neighbour_passed_by_a_folding_tip_is_kept(middle_fold_stereo):
    run = _run(middle_fold_stereo, view="right")
    res, t = run[-1]
    assert res.state == "tracking"
    assert _err(res, t, "ring", "right") < 3.0 and _err(res, t, "index", "right") < 6.0
    assert _err(res, t, "middle", "right") < 6.0
    # without the passer-by rule one of the two ends on the other's place
    res, t = _run(middle_fold_stereo, TrackerConfig(pass_check=False), view="right")[-1]
    assert max(_err(res, t, "ring", "right"), _err(res, t, "middle", "right")) > 15.0


def test_two_fingers_fold_and_the_others_stay(two_fold):
    res, t = _run(two_fold)[-1]
    assert res.state == "tracking"
    assert _err(res, t, "index") < 3.0 and _err(res, t, "middle") < 3.0
    assert _err(res, t, "ring") < 3.0 and _err(res, t, "thumb") < 3.0
