"""Multi-finger folds (issues #3, #4, #6): an "open hand" seen mid-fold must not restart the
tracker (``fold_open_guard``), and a folded tip lit from the cameras' side, brighter than the
shaded thumb or palm in front of which it ends, is found as a bright rounded end
(``fold_bright``). Seeded stereo renders of the 17-movement generator, noise-free (IR without
anti-aliasing, faster; CH as the benchmark renders it: the bright ends' shading depends on it);
truth from truth.jsonl; both refinements are the default (``refined`` on the dark background)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


def _render(tmp_path_factory, movement, seed, antialias=0):
    from handmimic.synth.sequence import generate_sequence
    out = tmp_path_factory.mktemp("foldbright") / f"{movement}_s{seed}"
    return generate_sequence(movement, seed, out, antialias=antialias, progress=False)


@pytest.fixture(scope="module")
def index_ring(tmp_path_factory):
    return _render(tmp_path_factory, "IR", 0)  # right view: an "open hand" found at frame 30, mid-fold


@pytest.fixture(scope="module")
def closed_hand(tmp_path_factory):
    return _render(tmp_path_factory, "CH", 2, antialias=4)  # right view: index and middle end bright, over the thumb


class _Starts(FingertipTracker):
    """A tracker that counts its (re)starts from an open hand."""

    def _started(self, hand, image=None, keep_reference=False):
        self.starts = getattr(self, "starts", 0) + 1
        return super()._started(hand, image, keep_reference)


def _run(path, cfg: TrackerConfig | None = None, view: str = "right"):
    seq = Sequence.open(path)
    tr = _Starts(cfg)
    res = None
    for fr in seq:
        res = tr.update(getattr(fr, view))
    return tr, res, seq.truth[-1]


def _err(res, t, name, view="right") -> float:
    p, q = res.points.get(name), t["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_fold_keys_default():
    cfg = TrackerConfig.from_dict({"fold_bright": False})
    assert not cfg.fold_bright and cfg.fold_open_guard and TrackerConfig().fold_bright


def test_open_hand_seen_mid_fold_does_not_restart(index_ring):
    tr, res, t = _run(index_ring)
    assert tr.starts == 1 and res.state == "tracking"
    assert _err(res, t, "index") < 6.0 and _err(res, t, "ring") < 6.0
    # without the guard: a second start mid-fold, on the middle phalanges' ends, and the folded
    # tips are never found (the new set-up's finger axes are turned)
    tr, res, t = _run(index_ring, TrackerConfig(fold_open_guard=False))
    assert tr.starts == 2
    assert max(_err(res, t, "index"), _err(res, t, "ring")) > 25.0


def test_bright_folded_tips_are_found(closed_hand):
    # fold_bright alone (thumb_follow off): in this view the thumb's own search moves the thumb
    # over the folded fingers and the middle ends 28 px off with both on (session 3 merge)
    tr, res, t = _run(closed_hand, TrackerConfig(thumb_follow=False))
    assert res.state == "tracking"
    assert tr.folded["index"] and tr.folded["middle"]
    assert _err(res, t, "index") < 30.0 and _err(res, t, "middle") < 15.0
    # dark ends only: both stay on their knuckles, at the top of the folded fingers
    tr, res, t = _run(closed_hand, TrackerConfig(fold_bright=False, thumb_follow=False))
    assert not tr.folded["index"] and not tr.folded["middle"]
    assert min(_err(res, t, "index"), _err(res, t, "middle")) > 35.0


def test_paper_method_unchanged_by_the_fold_keys(closed_hand):
    # "paper" never uses either: the same points whatever the keys say
    a = _run(closed_hand, TrackerConfig(method="paper"))[1]
    b = _run(closed_hand, TrackerConfig(method="paper", fold_bright=False, fold_open_guard=False))[1]
    assert a.points == b.points
