"""The thumb's candidates kept off the long fingers' columns (``thumb_follow_column_r``,
:mod:`handmimic.vision.thumb_column`) and last frame's winning track kept (``thumb_follow_keep``).

Ground truth: a constructed hand for :func:`on_column`; the rendered TM seed 16 (right view: the
thumb's track ends on the folded middle's knuckle, then on a still palm mark scoring 0.02 above the
resting cap, 16 px off at the last frame, while the true cap is found 1 px from the truth)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.config import TrackerConfig
from handmimic.vision.thumb_column import keep_off_columns, on_column


def _tr(**cfg):
    up = np.array([0.0, -1.0])  # image up
    hand = SimpleNamespace(radius=8.0, directions={k: up for k in ("index", "middle", "ring")})
    return SimpleNamespace(cfg=TrackerConfig(**cfg), hand=hand, _turn_est=0.0,
                           finger_lost={"index": False, "middle": False, "ring": False})


def test_column_config_validated():
    c = TrackerConfig()
    assert c.thumb_follow_column_r == 0.0 and c.thumb_follow_keep == 0.0  # off
    for bad in ({"thumb_follow_column_r": -1.0}, {"thumb_follow_column_up": -1.0},
                {"thumb_follow_column_down": -0.1}, {"thumb_follow_keep": -0.5}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_follow_column_r": 1.0}).thumb_follow_column_r == 1.0


def test_on_column_constructed():
    tr = _tr(thumb_follow_column_r=1.0, thumb_follow_column_up=6.0, thumb_follow_column_down=1.0)
    preds = {"index": np.array([100.0, 200.0]), "middle": np.array([140.0, 200.0]), "ring": np.array([180.0, 150.0])}
    assert on_column(tr, (141.0, 170.0), preds)  # ~4 radii above the middle's tip, 1 px across: its knuckle
    assert on_column(tr, (146.0, 200.0), preds)  # beside the tip, within a radius across
    assert not on_column(tr, (120.0, 170.0), preds)  # between index and middle (2.5 radii across both)
    assert not on_column(tr, (140.0, 220.0), preds)  # 2.5 radii below the middle's tip
    assert not on_column(tr, (140.0, 145.0), preds)  # past 6 radii above it
    tr.finger_lost["middle"] = True
    assert not on_column(tr, (141.0, 170.0), preds)  # a lost finger has no column
    cands = [SimpleNamespace(uv=np.array(p)) for p in ((181.0, 120.0), (120.0, 170.0))]
    assert [tuple(c.uv) for c in keep_off_columns(tr, cands, preds)] == [(120.0, 170.0)]
    assert keep_off_columns(_tr(), cands, preds) == cands  # off: all kept


@pytest.fixture(scope="module")
def tm16(render_seq):
    return render_seq("TM", 16)


def test_thumb_kept_on_its_cap(tm16, last_thumb_err):
    off = last_thumb_err(tm16, TrackerConfig(), "right")
    on = last_thumb_err(tm16, TrackerConfig(thumb_follow_column_r=0.3, thumb_follow_keep=1.5), "right")
    assert off > 10.0  # the track on the middle's knuckle, then on a still palm mark
    assert on < 3.0
