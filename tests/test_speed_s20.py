"""Session 20's equal-output speed-ups of the ik stage (``vision/speed20.py``): the forearm's axis
(``forearm_lean``: ``fist_forearm._axis_lean``, its compiled scans and their NumPy fallback) and the
thumb's cover cost (``uncovered_tail``: ``thumb_hidden._uncovered_cost_tail``). Each side of each
switch gives the same values bit for bit: on constructed scenes with the edge cases (a forearm
leaving the image, no forearm, lens distortion, NaN), and on every call the default pipeline makes
on a rendered closing hand (CH seed 0: the held fist turns the palm with the forearm, the folded ring
hides the thumb), with the two pipelines' records the same in lockstep."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from handmimic.hand import fist_forearm, thumb_hidden
from handmimic.vision import speed20
from test_hand_fist_forearm import _scene


def test_switches_registered():
    assert speed20.SWITCHES == {"forearm_lean": fist_forearm._LEAN, "uncovered_tail": thumb_hidden._TAIL}
    assert all(v[0] for v in speed20.SWITCHES.values())


@pytest.fixture
def switch():
    """``switch(on)``: every speed20 switch on or off (restored after the test, numba paths on)."""
    yield lambda on: speed20.use(on)
    speed20.use(True)
    fist_forearm._fast.use(True)
    thumb_hidden._tail_jit.use(True)


def _axes(masks, rig, pose, params, switch, min_edge=6):
    """forearm_axis with the switch off, on (compiled scans) and on with the NumPy scans."""
    out = []
    for on, jit in ((False, True), (True, True), (True, False)):
        switch(on)
        fist_forearm._fast.use(jit)
        out.append(fist_forearm.forearm_axis(masks, masks, rig, pose, params, min_edge))
    fist_forearm._fast.use(True)
    return out


def _same(out):
    a = out[0]
    for b in out[1:]:
        assert (a is None) == (b is None)
        if a is not None:
            assert np.array_equal(a, b)  # bit for bit


@pytest.mark.parametrize("turn, axis", [(0.0, (1, 0, 0)), (5.0, (1, 0, 0)), (-4.0, (0, 0, 1)),
                                        (6.0, (1, 0, 1)), (7.0, (1, 1, 0))])
def test_forearm_lean_gives_the_same_axis(turn, axis, switch):
    params, pose0, rig, Rt, masks = _scene(turn, axis)
    out = _axes(masks, rig, pose0, params, switch)
    assert out[0] is not None
    _same(out)
    # a distorted rig (one undistortion of the centre and both edges instead of three)
    D = np.array([-0.12, 0.05, 0.001, -0.002, 0.0])
    drig = dataclasses.replace(rig, D1=D, D2=0.7 * D)
    out = _axes(masks, drig, pose0, params, switch)
    assert out[0] is not None
    _same(out)
    # scans leaving the image (the hand near the border) and a strict edge count
    W = rig.size[0]
    shifted = {v: np.roll(m, W // 2 - 60, axis=1) for v, m in masks.items()}
    for me in (6, 20, 24):
        _same(_axes(shifted, rig, pose0, params, switch, me))


def test_forearm_lean_none_where_the_scan_finds_nothing(switch):
    params, pose0, rig, Rt, masks = _scene(0.0)
    empty = {v: np.zeros_like(m) for v, m in masks.items()}
    full = {v: np.full_like(m, 255) for v, m in masks.items()}
    for mk in (empty, full):
        out = _axes(mk, rig, pose0, params, switch)
        assert out[0] is None
        _same(out)


def test_fit_line_and_median_lean_equal():
    rng = np.random.default_rng(3)
    for n in range(2, 40):
        for _ in range(20):
            P = rng.normal(size=(n, 2)) * rng.uniform(0.1, 60, 2) + rng.normal(size=2) * 300
            if n > 6 and rng.random() < 0.3:
                P[rng.integers(0, n)] += 40.0  # an outlier for the second pass
            c0, d0 = fist_forearm._fit_line(P)
            c1, d1 = fist_forearm._fit_line_lean(P)
            assert np.array_equal(c0, c1) and np.array_equal(d0, d1)
            x = np.abs(rng.normal(size=n))
            assert fist_forearm._median(x) == float(np.median(x))
    x = np.array([1.0, np.nan, 2.0])
    assert np.isnan(fist_forearm._median(x))


def _uncovered_both(tips, cam, S, rad, r_tip, switch):
    out = []
    for on, jit in ((False, True), (True, True), (True, False)):
        switch(on)
        thumb_hidden._tail_jit.use(jit)
        out.append(thumb_hidden._uncovered_cost(tips, cam, (S, rad), r_tip))
    thumb_hidden._tail_jit.use(True)
    return out


def test_uncovered_tail_gives_the_same_costs(switch):
    rng = np.random.default_rng(11)
    kinds = set()
    for M, N in ((18, 1), (54, 37), (108, 400), (36, 2500)):
        tips = rng.normal(size=(3, N)) * 30 + np.array([[0.0], [0.0], [400.0]])
        cam = rng.normal(size=3)
        S = rng.normal(size=(M, 3)) * 30 + np.array([0.0, 0.0, 380.0])
        S[0] = tips[:, 0]  # a sample on a sight line at the tip, one behind it, one just in front
        S[1] = cam + 2.0 * (tips[:, 0] - cam)
        S[2] = cam + 0.5 * (tips[:, 0] - cam)
        rad = rng.uniform(5, 9, M // thumb_hidden._SAMPLES)
        for r_tip in (0.0, 7.5, 200.0):  # (200: every margin clipped at 0 or capped at 50 mm)
            out = _uncovered_both(tips, cam, S, rad, r_tip, switch)
            assert out[0].shape == (N,)
            kinds |= {"zero" if x == 0 else "capped" if x == (50.0 / thumb_hidden._SIGMA) ** 2 else "between"
                      for x in out[0].tolist()}
            for b in out[1:]:
                assert np.array_equal(out[0], b)
    assert kinds == {"zero", "capped", "between"}  # (every branch of the tail taken)
    tips[:, 1] = np.nan  # a NaN tip and a NaN sample: no cover there (inf: capped), as NumPy's
    S[5] = np.nan
    out = _uncovered_both(tips, cam, S, rad, 7.5, switch)
    assert out[0][1] == (50.0 / thumb_hidden._SIGMA) ** 2
    for b in out[1:]:
        assert np.array_equal(out[0], b)
    rad[1] = np.nan  # a NaN radius: NaN everywhere on both sides (the minima propagate it)
    out = _uncovered_both(tips, cam, S, rad, 7.5, switch)
    assert np.isnan(out[0]).all()
    for b in out[1:]:
        assert np.array_equal(out[0], b, equal_nan=True)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_uncovered_tail_gives_the_same_hidden_thumb(seed, switch, folded_ring_scene):
    """refine_under (the thumb under the folded ring: only the cover term and the prior) on hand-model
    scenes: the same joints and tip bit for bit with the switch off and on."""
    m, pose, J = folded_ring_scene(np.random.default_rng(seed))
    if seed == 2:
        J.update(middle_mcp_fe=70.0, middle_pip_fe=90.0, index_mcp_fe=65.0, index_pip_fe=85.0)
    cams = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}
    q_prev = [57.0, 2.0, 48.0, 42.0] if seed else None
    out = {}
    for on in (False, True):
        switch(on)
        out[on] = thumb_hidden.refine_under(m, pose, J, cams, q_prev)
    a, b = out[False], out[True]
    assert a is not None and a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]


@pytest.fixture(scope="module")
def ch0(render_seq):
    return render_seq("CH", 0)


@pytest.mark.slow  # (two pipelines on 55 rendered frames plus the replays: ~1-2 min under load)
def test_pipeline_calls_equal_on_a_render(ch0, switch, same_records, lockstep_run):
    """The default pipeline on a rendered closing hand, two pipelines in lockstep (every speed20 switch
    off in one, on in the other): each forearm_axis and _uncovered_cost call the switched-on pipeline
    makes gives the same answer bit for bit with the switch off (replayed on the same inputs), the
    trackers' 2-D points are bit-equal, and the records agree (same_records); both replaced steps ran."""
    from handmimic.io.sequence import Sequence

    seen = {"axis": [], "cost": []}
    orig_axis, orig_cost = fist_forearm.forearm_axis, thumb_hidden._uncovered_cost

    def axis(images, masks, rig, pose, params, min_edge=6):
        got = orig_axis(images, masks, rig, pose, params, min_edge)
        if fist_forearm._LEAN[0]:
            fist_forearm._LEAN[0] = False
            want = orig_axis(images, masks, rig, pose, params, min_edge)
            fist_forearm._LEAN[0] = True
            seen["axis"].append(got is None if want is None else (got is not None and np.array_equal(got, want)))
        return got

    def cost(tips, cam, occ_s, r_tip):
        got = orig_cost(tips, cam, occ_s, r_tip)
        if thumb_hidden._TAIL[0]:
            thumb_hidden._TAIL[0] = False
            want = orig_cost(tips, cam, occ_s, r_tip)
            thumb_hidden._TAIL[0] = True
            seen["cost"].append(np.array_equal(got, want))
        return got

    seq = Sequence.open(ch0)
    mp = pytest.MonkeyPatch()
    mp.setattr(fist_forearm, "forearm_axis", axis)
    mp.setattr(thumb_hidden, "_uncovered_cost", cost)
    try:
        recs, _, _ = lockstep_run(seq, switch)
    finally:
        mp.undo()
    assert len(seen["axis"]) > 10 and all(seen["axis"]), seen["axis"]
    assert len(seen["cost"]) > 10 and all(seen["cost"]), len(seen["cost"])
    same_records(recs[True], recs[False])
