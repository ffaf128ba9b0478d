"""Folded tips placed below the true one (issue #3/#6, "the lowest end wins"): a bright end
whose tip disc a dark seam cuts is another surface's (``fold_bright_seam``), and a folded tip's
settle search does not move it to a lower bright end while its own dark end is still found where
it is (``fold_settle_stay``). Seeded stereo renders of the 17-movement generator as the benchmark
renders them (noise-free); truth from truth.jsonl; both keys off by default."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def thumb_index(render_seq):
    return render_seq("TI", 1)  # right view: the index folds onto the thumb crossing below it


@pytest.fixture(scope="module")
def three_fingers(render_seq):
    return render_seq("IMR", 1)  # left view: the index's shaded cap, a bright palm end below


def _final_err(path, cfg: TrackerConfig, view: str, name: str) -> float:
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = None
    for fr in seq:
        res = tr.update(getattr(fr, view))
    assert res.state == "tracking" and tr.folded[name]
    p, q = res.points.get(name), seq.truth[-1]["points"][name][view]
    return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")


def test_keys_default_off_and_validated():
    cfg = TrackerConfig()
    assert cfg.fold_bright_seam == 0.0 and not cfg.fold_settle_stay
    cfg = TrackerConfig.from_dict({"fold_bright_seam": 0.65, "fold_settle_stay": True})
    assert cfg.fold_bright_seam == 0.65 and cfg.fold_settle_stay
    with pytest.raises(Exception):
        TrackerConfig(fold_bright_seam=1.5)


def test_bright_end_cut_by_a_seam_is_not_the_folded_tip(thumb_index):
    # without: the thumb's body below the index's shaded end wins as the lowest bright end (10 px)
    # (fold_seam_place, on by default, moves that end up above the seam instead: off here)
    off = {"fold_seam_place": 0.0, "fold_seam_centre": False, "fold_seam_hold": False}
    assert _final_err(thumb_index, TrackerConfig(**off), "right", "index") > 8.0
    assert _final_err(thumb_index, TrackerConfig(fold_bright_seam=0.65, **off), "right", "index") < 5.0


def test_settle_keeps_the_tip_its_own_dark_end_still_marks(three_fingers):
    # without: the settle search moves the folded index 18 px down onto a bright end of the palm
    # (fold_seam_place + fold_seam_hold, on by default, keep it too: 1.6 px; off here)
    off = {"fold_seam_place": 0.0, "fold_seam_centre": False, "fold_seam_hold": False}
    assert _final_err(three_fingers, TrackerConfig(**off), "left", "index") > 12.0
    assert _final_err(three_fingers, TrackerConfig(fold_settle_stay=True, **off), "left", "index") < 4.0
    assert _final_err(three_fingers, TrackerConfig(), "left", "index") < 4.0
