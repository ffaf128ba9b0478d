"""Session 19's equal-output speed-ups (``vision/speed19.py``): the dark background's boolean hand mask
and window fill in one uint8 comparison (``mask_bool``), ``fastgroup.groups``' tail from lists
(``group_lists``), ``thumb_hidden._uncovered_fast`` in one buffer (``uncovered_inplace``). Each side of
each switch gives the same values: on constructed inputs with the edge cases, and on a rendered sequence
(TM seed 12, as test_speed_s17: the thumb over the palm, folds) the pipeline's records."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from handmimic.hand import thumb_hidden
from handmimic.vision import extract, fastdist, fastgroup, fastmask, speed19
from handmimic.vision.extract import Peak
from handmimic.vision.segment import Background, hand_mask


def test_switches_registered():
    assert speed19.SWITCHES == {"mask_bool": fastmask._ON, "group_lists": fastgroup._LISTS,
                                "uncovered_inplace": thumb_hidden._INPLACE, "bank_shared": extract._SHARED,
                                "hypot_scalar": fastdist._ON}
    assert all(v[0] for v in speed19.SWITCHES.values())


@pytest.fixture
def switch():
    """``switch(on)``: every speed19 switch on or off (restored after the test)."""
    yield lambda on: speed19.use(on)
    speed19.use(True)


def test_hand_mask_bool_equals_the_thresholded_mask(switch):
    rng = np.random.default_rng(5)
    g = rng.integers(0, 256, (37, 41)).astype(np.uint8)
    g[0, :4] = (0, 254, 255, 128)
    bgr = cv2.cvtColor(g, cv2.COLOR_GRAY2BGR)
    # fractional, whole, out-of-range and edge thresholds (0 <= ithresh <= 254 takes the new path)
    thrs = [-3.0, -0.5, 0.0, 0.5, 1.0, 17.0, 99.99, 100.0, 100.01, 254.0, 254.5, 255.0, 255.5, 260.0]
    rois = (None, (3, 4, 30, 33), (-5, 2, 10, 20), (10, 10, 10, 20))
    for thr in thrs:
        bg = Background("dark", thr)
        for pol in (None, 1, -1):
            for img in (g, bgr):
                for roi in rois:
                    try:
                        want = hand_mask(img, bg, roi, pol) > 0
                    except cv2.error:  # (an empty colour window: hand_mask's own error, both ways)
                        for on in (True, False):
                            switch(on)
                            with pytest.raises(cv2.error):
                                fastmask.hand_mask_bool(img, bg, roi, pol)
                        continue
                    for on in (True, False):
                        switch(on)
                        got = fastmask.hand_mask_bool(img, bg, roi, pol)
                        assert got.dtype == np.bool_ and got.shape == want.shape, (thr, pol, roi)
                        assert np.array_equal(got, want), (thr, pol, roi, on)
    # a wall takes hand_mask itself
    wall = Background("wall", 12.0, model=np.full(g.shape, 60.0, np.float32))
    switch(True)
    assert np.array_equal(fastmask.hand_mask_bool(g, wall, (3, 4, 30, 33), 1), hand_mask(g, wall, (3, 4, 30, 33), 1) > 0)


def test_fill_fraction_equals_the_float_comparison(switch):
    rng = np.random.default_rng(6)
    crop = rng.integers(0, 256, (29, 33)).astype(np.uint8)
    for t in [-1.0, 0.0, 0.3, 1.0, 37.5, 128.0, 200.999, 254.0, 254.9, 255.0, 300.0, math.nan, math.inf]:
        want = np.count_nonzero(crop > t) / max(crop.size, 1)
        for on in (True, False):
            switch(on)
            assert fastmask.fill_fraction(crop, t) == want, (t, on)
            assert fastmask.fill_fraction(crop.astype(np.float32) + 0.25, t) == \
                np.count_nonzero(crop.astype(np.float32) + 0.25 > t) / crop.size
    assert fastmask.fill_fraction(np.zeros((0, 5), np.uint8), 3.0) == 0.0


def test_uncovered_inplace_equals_the_temporaries(switch):
    rng = np.random.default_rng(7)
    for M, N in ((18, 1), (54, 37), (108, 400)):
        tips = rng.normal(size=(3, N)) * 30 + np.array([[0.0], [0.0], [400.0]])
        cam = rng.normal(size=3)
        S = rng.normal(size=(M, 3)) * 30 + np.array([0.0, 0.0, 380.0])
        S[0] = tips[:, 0]  # a sample on a sight line, one behind the tip
        S[1] = cam + 2.0 * (tips[:, 0] - cam)
        rad = rng.uniform(5, 9, M // thumb_hidden._SAMPLES)
        switch(False)
        want = thumb_hidden._uncovered_fast(tips, cam, S, rad)
        switch(True)
        got = thumb_hidden._uncovered_fast(tips, cam, S, rad)
        assert got.shape == (N,) and np.array_equal(got, want)
    tips[:, 1] = np.nan  # a NaN depth: inf there on both sides, the same NaN elsewhere
    switch(False)
    want = thumb_hidden._uncovered_fast(tips, cam, S, rad)
    switch(True)
    assert np.array_equal(thumb_hidden._uncovered_fast(tips, cam, S, rad), want, equal_nan=True)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_uncovered_inplace_gives_the_same_hidden_thumb(seed, switch, folded_ring_scene):
    """refine / refine_under (eq. 6 with the cover term) on hand-model scenes, the ring folded over the
    thumb: the same joints and tip bit for bit with the switch off and on."""
    rng = np.random.default_rng(seed)
    m, pose, J = folded_ring_scene(rng)
    cams = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}
    ring = thumb_hidden.occluders(m, pose, J)[0][0]
    rays = {v: (c, ring[1] - c + rng.normal(0, 3, 3)) for v, c in cams.items()}
    q_prev = [57.0, 2.0, 48.0, 42.0] if seed else None
    out = {}
    for on in (False, True):
        switch(on)
        out[on] = (thumb_hidden.refine(m, pose, J, rays, cams, q_prev),
                   thumb_hidden.refine_under(m, pose, J, cams, q_prev))
    for a, b in zip(out[False], out[True]):
        assert a is not None and a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]


def test_bank_shared_gives_the_same_templates(switch):
    """Extractors of one radius share one bank (and one half-ring bank) with the switch on, each its own
    with it off; the templates are equal to a fresh template_bank's either way."""
    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.templates import template_bank

    cfg = TrackerConfig()
    for on in (True, False):
        switch(on)
        a, b = extract.Extractor(cfg, 9.3), extract.Extractor(cfg, 9.3)
        ba, bb = a.bank(6.2), b.bank(6.2)
        assert (ba is bb) == on and (a.rim_bank() is b.rim_bank()) == on
        fresh = template_bank(6.25, cfg.orientations, cfg.margin_r)
        for t, u, f in zip(ba, bb, fresh):
            assert t.half == u.half == f.half and t.angle_deg == u.angle_deg == f.angle_deg
            assert np.array_equal(t.image, f.image) and np.array_equal(u.image, f.image)
        for (d, t), (e, u) in zip(a.rim_bank()[1], b.rim_bank()[1]):
            assert np.array_equal(d, e) and np.array_equal(t, u)
    switch(True)
    c = extract.Extractor(cfg, 11.0)
    assert c.bank(6.2) is not extract.Extractor(cfg, 9.3).bank(7.9)  # another radius: another bank


def test_hypot_scalar_gives_the_same_distances(switch):
    """dist / dist3 against math.hypot(*(a - b)) / math.hypot(*(a - b - c)) on float64 points, float64
    against tuples of Python floats (the ViewResult points), float32 pairs, huge and tiny offsets."""
    rng = np.random.default_rng(9)
    for _ in range(2000):
        s = 10.0 ** rng.uniform(-6, 4)
        a, b, c = (rng.normal(300, 200, 2) * rng.choice([1.0, s]) for _ in range(3))
        cases = [(a, b), (a, tuple(b.tolist())), (a.astype(np.float32), b.astype(np.float32)), (a, a)]
        for x, y in cases:
            want = math.hypot(*(x - y))
            for on in (True, False):
                switch(on)
                got = fastdist.dist(x, y)
                assert got == want and type(got) is float
        want3 = math.hypot(*(a - b - c))
        for on in (True, False):
            switch(on)
            assert fastdist.dist3(a, b, c) == want3


def _peaks_rows(rng, n, T=5):
    rows = np.empty((n, 4))
    rows[:, 0] = rng.integers(0, 40, n)
    rows[:, 1] = rng.integers(0, 40, n)
    rows[:, 2] = rng.uniform(0.3, 1.0, n)
    rows[:, 3] = rng.integers(0, T, n)
    return rows


@pytest.mark.skipif(not fastgroup.enabled(), reason="numba")
def test_group_lists_give_the_same_groups(switch):
    rng = np.random.default_rng(8)
    nonempty = 0
    for trial in range(300):
        rows = _peaks_rows(rng, int(rng.integers(1, 60)))
        if trial % 7 == 0:
            rows[:, 3] = 0  # only the circle: every group dropped
        args = (rows, (int(rng.integers(0, 300)), int(rng.integers(0, 300))), 9, 0.5, 0.5, 6.0,
                int(rng.integers(1, 4)), int(rng.integers(1, 6)), Peak)
        switch(False)
        want = fastgroup.groups(*args)
        switch(True)
        got = fastgroup.groups(*args)
        assert got == want
        if want:
            nonempty += 1
            assert all(type(p.u) is float and type(p.template) is int for g in got for p in g)
    assert nonempty > 60


@pytest.fixture(scope="module")
def tm12(render_seq):
    return render_seq("TM", 12)


def test_pipeline_points_equal_on_a_render(tm12, switch, same_records, lockstep_run):
    """Two pipelines on a rendered sequence in lockstep (as benchmarks/bench_lockstep.py), every speed19
    switch off in one and on in the other: the trackers' 2-D points bit for bit, the records the same
    (states; 3-D points and joints within 1e-3: two pipelines of one tree in one process differ by up to
    ~1e-4 in those, bench_lockstep's ``none``); each switch's new path taken there."""
    from handmimic.io.sequence import Sequence

    calls = {"mask": 0, "groups": 0}
    orig = (fastmask.hand_mask_bool, fastgroup.groups)

    def mask(*a, **k):
        calls["mask"] += fastmask._ON[0]
        return orig[0](*a, **k)

    def groups(*a, **k):
        calls["groups"] += fastgroup._LISTS[0]
        return orig[1](*a, **k)

    seq = Sequence.open(tm12)
    mp = pytest.MonkeyPatch()
    mp.setattr(fastmask, "hand_mask_bool", mask)
    mp.setattr(fastgroup, "groups", groups)
    try:
        recs, tracked, _ = lockstep_run(seq, switch)
    finally:
        mp.undo()
    assert tracked > 20 and calls["mask"] > 100 and calls["groups"] > 100, (tracked, calls)
    same_records(recs[True], recs[False])
