"""conftest's ``real_run``: the shared real-video tracker runs that the real-video tests read.

Its claims: a run continued to more frames gives the records a fresh tracker gives over the
first frames (so a test asking for 200 frames reads what a test asking for 581 continued), equal
configurations share one run, and a test may change what it got without changing another's."""

from __future__ import annotations

import cv2
import numpy as np

from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


def test_a_continued_run_is_a_fresh_trackers_and_copies_are_private(real_run, real_video):
    short = real_run({}, 12)
    longer = real_run({"wall_open_check_every": TrackerConfig().wall_open_check_every}, 40)  # the defaults too
    assert len(short) == 12 and len(longer) == 40
    assert short == longer[:12]
    # a fresh tracker over the same frames, on one OpenCV thread as real_run tracks
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        tr = FingertipTracker()
        for i, f in enumerate(real_video(40)):
            res = tr.update(f)
            r = longer[i]
            assert r.state == res.state and r.points == res.points, i
            assert r.filters == {k: tuple(float(x) for x in tr.filters[k].position) for k in tr.filters}, i
            assert r.radius == (tr.hand.radius if tr.hand else None) and r.tracker_state == tr.state, i
    finally:
        cv2.setNumThreads(threads)
    assert cv2.getNumThreads() == threads  # real_run restored the count too
    assert longer[-1].bg_kind == "wall" and longer[-1].bg_skin == "sat" and longer[-1].state == "tracking"
    # another configuration is another run: the thumb fold off loses the folded thumb on 17-30
    off = real_run({"wall_thumb_fold": False}, 40)
    assert any(a.points["thumb"] != b.points["thumb"] for a, b in zip(off, longer))
    # a test changing its records changes nobody else's
    longer[0].points["thumb"] = None
    longer[5].filters.clear()
    again = real_run({}, 40)
    assert again[0].points["thumb"] is not None and again[5].filters
    assert np.isfinite(again[5].filters["thumb"]).all()
