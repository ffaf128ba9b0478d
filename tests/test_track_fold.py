"""A finger folding over the palm (the tip curls down toward the wrist, below the PIP knuckle).

Without ``fold_search`` the tracker locks onto the knuckle at the top of the folded finger's
silhouette; with it (``refined``, the default) the tip is looked for as a dark rounded end
pointing toward the wrist on the finger's axis, and followed to the end of the fold.
"""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def closing_index(render_seq):
    return render_seq("I", 0, frames=45, mono=True, antialias=0)


def _last_error(path, cfg: TrackerConfig, name: str = "index") -> tuple[float, str]:
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = None
    for fr in seq:
        res = tr.update(fr.left)
    truth = seq.truth[-1]["points"][name]["left"]
    p = res.points[name]
    return (float(np.hypot(p[0] - truth[0], p[1] - truth[1])) if p is not None else float("inf")), res.state


def test_fold_config_keys_validated():
    assert TrackerConfig().fold_on
    assert not TrackerConfig(fold_search=False).fold_on
    assert not TrackerConfig(method="paper", fold_search=True).fold_on
    with pytest.raises(Exception):
        TrackerConfig(fold_zone=0.0)
    with pytest.raises(Exception):
        TrackerConfig(fold_expect_r=0.0)


def test_without_fold_search_the_tip_stays_on_the_knuckle(closing_index):
    err, _ = _last_error(closing_index, TrackerConfig(fold_search=False))
    assert err > 15.0  # what the fold search is for (the knuckle is ~3 tip radii above the tip)


def test_default_tracker_keeps_the_other_fingers_through_a_fold(closing_index):
    err, state = _last_error(closing_index, TrackerConfig(), "middle")
    assert state == "tracking" and err < 3.0


def test_folded_tip_is_followed_to_the_end(closing_index):
    err, state = _last_error(closing_index, TrackerConfig())
    assert state == "tracking" and err < 4.0
