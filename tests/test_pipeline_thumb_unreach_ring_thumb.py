"""``TrackerConfig.thumb_unreach_ring_deg`` (session 10): no thumb re-find while the previous
frame's solve has the ring folded. Ground truth: rendered TR seed 21, the thumb opposing the folded
ring: without the gate the re-find moves both views onto another cap pair the thumb chain reaches
(43 px off in both views, ~31 mm in 3-D); with it the run is the one without the re-find (the
thumb hidden under the ring, ``source`` "hidden"). Measured without ``thumb_hidden_under``
(session 11), which solves that thumb from the hand model even after the ungated re-find."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import thumb_unreach
from handmimic.vision.config import TrackerConfig
from test_pipeline_thumb_unreach_thumb import _last  # the last frame's thumb after a pipeline run


def test_ring_gate_config():
    cfg = TrackerConfig()
    assert cfg.thumb_unreach and cfg.thumb_unreach_lost  # on by default since session 10
    assert cfg.thumb_unreach_ring_deg == 40.0
    assert TrackerConfig(thumb_unreach_ring_deg=0.0).thumb_unreach_ring_deg == 0.0  # 0 = no gate
    with pytest.raises(HandmimicError):
        TrackerConfig(thumb_unreach_ring_deg=-1.0)
    assert TrackerConfig.from_dict({"thumb_unreach_ring_deg": 55.0}).thumb_unreach_ring_deg == 55.0


def test_ring_folded_reads_the_previous_solve():
    def solver(mcp_deg, pip_deg):
        return SimpleNamespace(_prev={"ring": (0.1, math.radians(mcp_deg), math.radians(pip_deg))})

    assert thumb_unreach.ring_folded(solver(30.0, 20.0), 40.0)  # 50 deg of MCP + PIP
    assert not thumb_unreach.ring_folded(solver(20.0, 15.0), 40.0)  # 35 deg
    assert not thumb_unreach.ring_folded(solver(30.0, 20.0), 60.0)
    assert not thumb_unreach.ring_folded(SimpleNamespace(_prev={}), 40.0)  # no solve yet
    assert not thumb_unreach.ring_folded(SimpleNamespace(), 40.0)


def test_apply_does_nothing_with_the_ring_folded():
    """The gate answers before any image or tracker is read: a pending re-find is forgotten."""
    cfg = TrackerConfig()
    tr = SimpleNamespace(cfg=cfg)  # no filters, hand or images: touching them would raise
    res = SimpleNamespace(state="tracking", points={"thumb": (10.0, 20.0)}, extra={})
    state = {"seen": (np.zeros(2), np.zeros(2))}
    solver = SimpleNamespace(_prev={"ring": (0.0, math.radians(45.0), math.radians(30.0))})
    assert thumb_unreach.apply(tr, tr, res, res, (None, None), None, state, 600.0, solver) == []
    assert state["seen"] is None
    assert res.points["thumb"] == (10.0, 20.0)


@pytest.fixture(scope="module")
def tr21(render_seq):
    return render_seq("TR", 21)


UNDER_OFF = {"thumb_hidden_under": None}


def test_the_thumb_opposing_the_folded_ring_is_not_refound(tr21):
    nogate, t, _ = _last(tr21, {"thumb_unreach_ring_deg": 0.0}, UNDER_OFF)
    gate, _, _ = _last(tr21, {}, UNDER_OFF)
    off, _, _ = _last(tr21, {"thumb_unreach": False}, UNDER_OFF)
    for v in ("left", "right"):
        assert math.hypot(nogate[v][0] - t[v][0], nogate[v][1] - t[v][1]) > 35.0  # another cap pair
        assert gate[v] == pytest.approx(off[v], abs=1e-3)  # the gate: as without the re-find
    assert float(np.linalg.norm(np.subtract(nogate["xyz"], t["xyz"]))) > 25.0
    assert gate["source"] == "hidden"
    assert gate["xyz"] == pytest.approx(off["xyz"], abs=1e-2)
    assert float(np.linalg.norm(np.subtract(gate["xyz"], t["xyz"]))) < 20.0


def test_the_thumb_hidden_under_the_ring_survives_the_ungated_refind(tr21):
    """With ``thumb_hidden_under`` (the default since session 11) the thumb opposing the folded ring
    comes from the hand model: the ungated re-find's wrong cap pair no longer moves it in 3-D."""
    nogate, t, _ = _last(tr21, {"thumb_unreach_ring_deg": 0.0})
    assert nogate["source"] == "hidden"
    assert float(np.linalg.norm(np.subtract(nogate["xyz"], t["xyz"]))) < 10.0
