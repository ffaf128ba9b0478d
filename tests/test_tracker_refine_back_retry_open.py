"""TrackerConfig.refine_back_retry_r with refine_back_retry_open on a rendered open hand with truth:
seed 11's still open index (the four semicircles' direction 42 deg off it) sits 4 px down the finger
in both views without the retry, within 1 px with it."""
import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


def _index_errors(seq_dir, **kw):
    seq = Sequence.open(seq_dir)
    out = {}
    for view in ("left", "right"):
        tr = FingertipTracker(TrackerConfig(**kw))
        errs = []
        for i, fr in enumerate(seq.frames()):
            res = tr.update(fr.left if view == "left" else fr.right)
            p = res.points.get("index")
            if 4 <= i < 10 and p is not None:
                errs.append(float(np.hypot(*(np.array(p) - np.array(seq.truth[i]["points"]["index"][view])))))
        out[view] = float(np.median(errs))
    return out, tr


@pytest.fixture(scope="module")
def open11(render_seq):
    return render_seq("OH", 11, frames=16)


def test_the_retry_puts_seed_11s_open_index_on_its_tip(open11):
    off, _ = _index_errors(open11)
    on, tr = _index_errors(open11, refine_back_retry_r=0.75, refine_back_retry_open=True)
    assert min(off.values()) > 2.5
    assert max(on.values()) < 1.0
    assert tr.extractor.retry_ok is False  # outside the proposals' refine, no retry in open mode
