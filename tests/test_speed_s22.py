"""Session 22's equal-output speed-ups (``vision/speed22.py``): the extractor's INTER_AREA window shrink
compiled (``area_resize``: ``vision/fastarea.py``, OpenCV's general area path), the half-ring peaks'
maximum map plane by plane with the suppression's rows scanned again only where they can change
(``greedy_planes``: ``fastmatch._greedy``), and the TM_CCOEFF_NORMED normalisation vectorised
(``normed_select``: ``fastmatch._normed_sel``). Each side of each switch gives the same values bit for
bit: the resize on random windows, views, and the shapes and factors the tracker uses (and cv2's own
result where the compiled path does not apply), the peaks on random stacks with ties and suppressed
values, the normalisation on random stacks with flat windows and clamped responses, the template search
and the cap search on drawn hands, and the default pipeline's 2-D points on a rendered closing hand."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.vision import fastarea, fastmatch, speed22

needs_numba = pytest.mark.skipif(not fastmatch.HAVE_NUMBA, reason="numba absent: cv2's and NumPy's paths only")


def test_switches_registered():
    assert speed22.SWITCHES == {"area_resize": fastarea._ON, "greedy_planes": fastmatch._GREEDY_PLANES,
                                "normed_select": fastmatch._SELECT}
    assert speed22.DEFAULTS == {"area_resize": True, "greedy_planes": True, "normed_select": True}


@pytest.fixture
def switch():
    """``switch(on)``: every speed22 switch on or off; the shipped states are restored after the test."""
    speed22.use(True)
    yield lambda on: speed22.use(on)
    speed22.restore()


@pytest.fixture
def area_calls(monkeypatch):
    """``[n]``: how many times the compiled area kernel ran during the test (fastarea._area wrapped)."""
    hits = [0]
    orig = fastarea._area

    def counted(*a):
        hits[0] += 1
        return orig(*a)

    monkeypatch.setattr(fastarea, "_area", counted)
    return hits


def _cv_area(img, s):
    return cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)


@needs_numba
def test_resize_area_is_cv2s_on_random_windows(switch, area_calls):
    """Random uint8 windows (sides 4-150, some of few grey levels: exact halves in the weights), factors
    of every kind: the compiled loop and cv2 give the same pixels, and most calls take the loop."""
    assert fastarea.self_check(200, seed=3)
    area_calls[0] = 0  # count the loop below only
    rng = np.random.default_rng(7)
    n = 0
    for i in range(3000):
        h, w = int(rng.integers(4, 151)), int(rng.integers(4, 151))
        img = rng.integers(0, 256, (h, w)).astype(np.uint8)
        if i % 4 == 0:
            img = (img // 85 * 85).astype(np.uint8)
        s = float([rng.uniform(0.1, 1.0), 6.0 / rng.uniform(6, 20), 32.0 / rng.integers(33, 200)][i % 3])
        if round(w * s) < 1 or round(h * s) < 1:
            continue
        got = fastarea.resize_area(img, s, s)
        want = _cv_area(img, s)
        assert got.dtype == np.uint8 and got.shape == want.shape and np.array_equal(got, want), (img.shape, s)
        n += 1
    assert area_calls[0] > 0.8 * n


@needs_numba
def test_resize_area_on_views_and_the_trackers_factors(switch):
    """Windows cut out of a frame (non-contiguous views) at the tracker's factors (min(6 / r, 32 / side)
    for tip radii 7-13 px): the same pixels as cv2; off, cv2's own call."""
    rng = np.random.default_rng(1)
    frame = cv2.GaussianBlur(rng.integers(0, 256, (480, 640)).astype(np.uint8), (5, 5), 1.5)
    for r in (7.2, 7.7, 9.0, 12.2, 12.39):
        for side in (37, 39, 40, 62, 63, 103, 104):
            x0, y0 = int(rng.integers(0, 640 - side)), int(rng.integers(0, 480 - side))
            crop = frame[y0:y0 + side, x0:x0 + side - int(rng.integers(0, 2))]
            s = min(6.0 / r, 32.0 / side)
            want = _cv_area(crop, s)
            for on in (True, False):
                switch(on)
                assert np.array_equal(fastarea.resize_area(crop, s, s), want), (r, side, on)


def test_resize_area_leaves_the_other_cases_to_cv2(switch):
    """An integer factor (cv2's fast path), an enlargement, the window's own size (a copy), a colour
    window and a float window are cv2's own result."""
    rng = np.random.default_rng(2)
    img = rng.integers(0, 256, (60, 64)).astype(np.uint8)
    for s in (0.5, 0.25, 1.5, 0.999):  # (0.999: cvRound(64 * 0.999) = 64, the same size: cv2 copies)
        assert fastarea._plan(img.shape, s, s) is None
        assert np.array_equal(fastarea.resize_area(img, s, s), _cv_area(img, s))
    assert fastarea._plan(img.shape, 0.49, 0.49) is not None
    col = rng.integers(0, 256, (40, 44, 3)).astype(np.uint8)
    assert np.array_equal(fastarea.resize_area(col, 0.49, 0.49), _cv_area(col, 0.49))
    f32 = rng.random((40, 44)).astype(np.float32)
    assert np.array_equal(fastarea.resize_area(f32, 0.49, 0.49), _cv_area(f32, 0.49))


def _stack(rng, T=8, h=40, w=50, ties=False, low=-1.0):
    a = rng.uniform(low, 1.0, (T, h, w)).astype(np.float32)
    if ties:  # few distinct values: equal maxima within a row and across planes
        a = (np.round(a * 3) / 3).astype(np.float32)
    return a


@needs_numba
def test_greedy_planes_gives_the_same_peaks():
    """Random stacks (with many ties; a third with values below -1, where the suppression's -1 raises a
    row's maximum), every k up to more peaks than fit, thresholds down to below -1: both loops give the
    same rows."""
    rng = np.random.default_rng(4)
    for i in range(300):
        T = int(rng.integers(1, 9))
        resps = _stack(rng, T, int(rng.integers(1, 45)), int(rng.integers(1, 45)), ties=i % 2 == 0,
                       low=-3.0 if i % 3 == 0 else -1.0)
        k = int(rng.integers(0, 60))
        ms = float(rng.choice([0.3, 0.0, -0.5, -1.0, -2.0]))
        sup = int(rng.integers(1, 8))
        a = fastmatch._greedy(resps, k, ms, sup, False)
        b = fastmatch._greedy(resps, k, ms, sup, True)
        assert a.shape == b.shape and np.array_equal(a, b), i
    # a row all below -1 above the first peak: the square's -1 makes it the next peak's row
    r = np.full((1, 3, 20), -2.0, np.float32)
    r[0, 1, 10] = 0.5
    want = fastmatch._greedy(r, 3, -5.0, 1, False)
    assert want[1, :3].tolist() == [9.0, 0.0, -1.0]
    assert np.array_equal(fastmatch._greedy(r, 3, -5.0, 1, True), want)


def _normed_args(rng, T=5, H=60, W=70, n=19, flat=False):
    img = cv2.GaussianBlur(rng.integers(0, 256, (H, W)).astype(np.float32), (0, 0), 2.0)
    if flat:
        img[10:40, 5:45] = 77.0  # windows with no variance: scored 0
    tpl = [rng.standard_normal((n, n)).astype(np.float32) for _ in range(T)]
    tpl[0] = img[20:20 + n, 30:30 + n].copy()  # a template of the image itself: responses near +1
    cc = np.empty((T, H - n + 1, W - n + 1), np.float32)
    for k, t in enumerate(tpl):
        cv2.matchTemplate(img, t, cv2.TM_CCORR, cc[k])
    s1, s2 = cv2.integral2(img, sdepth=cv2.CV_64F)
    return img, tpl, cc, s1, s2


@needs_numba
def test_normed_select_gives_the_same_values():
    """The vectorised normalisation against _normed on random windows, flat windows and a template cut
    from the image (the +-1 clamp), bit for bit; and against cv2's TM_CCOEFF_NORMED through match_stack
    (with and without ``out``)."""
    rng = np.random.default_rng(6)
    for i in range(40):
        img, tpl, cc, s1, s2 = _normed_args(rng, flat=i % 2 == 0)
        tm, tn = fastmatch._plan(tpl)
        n = tpl[0].shape[0]
        want = fastmatch._normed(cc.copy(), s1, s2, tm, tn, n, np.empty_like(cc))
        got = fastmatch._normed_sel(cc, s1, s2, tm, tn, n, np.empty_like(cc))
        assert np.array_equal(want.view(np.uint32), got.view(np.uint32)), i
        ref = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpl])
        for sel in (True, False):
            fastmatch._SELECT[0] = sel
            try:
                assert np.array_equal(fastmatch.match_stack(img, tpl), ref)
                out = np.empty_like(ref)
                assert fastmatch.match_stack(img, tpl, out) is out and np.array_equal(out, ref)
            finally:
                fastmatch._SELECT[0] = True
        assert (want == 0).any() if i % 2 == 0 else True  # (the flat windows were scored 0)


def _hand_image(seed):
    rng = np.random.default_rng(seed)
    img = np.full((200, 240), 15, np.uint8)
    cv2.ellipse(img, (120, 140), (60, 45), 0, 0, 360, 170, -1)
    for k in range(4):  # fingers with rounded ends
        x = 75 + 30 * k + int(rng.integers(-4, 5))
        top = int(rng.integers(30, 70))
        cv2.rectangle(img, (x - 10, top), (x + 10, 140), 165, -1)
        cv2.circle(img, (x, top), 10, 165, -1)
        cv2.circle(img, (x, int(rng.integers(100, 130))), 9, 120, 2)  # a folded cap's rim
    img = cv2.GaussianBlur(img, (5, 5), 0)
    return np.clip(img.astype(np.int16) + rng.integers(-6, 7, img.shape), 0, 255).astype(np.uint8)


def _sig(cands):
    return [(c.uv.tobytes(), c.direction.tobytes(), c.score, c.count, c.edge_found, c.strength,
             c.centroid.tobytes(), c.rim) for c in cands]


@needs_numba
def test_template_and_rim_searches_equal_on_drawn_hands(switch):
    """Extractor.extract_crop (plain and inverted) and rim_tips (the cap search's settings) on drawn hands
    at the tracker's window sizes and radii: the same candidates with every switch on and off."""
    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.extract import Extractor

    cfg = TrackerConfig()
    n_found = 0
    for seed in range(6):
        img = _hand_image(seed)
        for r in (7.7, 9.0, 12.2):
            ex = Extractor(cfg, r, 1)
            for side in (int(round(5 * r)) + 1, 62, 104):
                for x0 in range(0, 240 - side, 37):
                    y0 = (x0 * 7) % max(1, 200 - side)
                    crop = img[y0:y0 + side, x0:x0 + side]
                    for inv in (False, True):
                        got = {}
                        for on in (True, False):
                            switch(on)
                            got[on] = _sig(ex.extract_crop(crop, (x0, y0), invert=inv))
                        assert got[True] == got[False], (seed, r, side, x0, inv)
                        n_found += len(got[True])
            crop = img[20:190, 30:220]
            m = crop > 40
            got = {}
            for on in (True, False):
                switch(on)
                got[on] = _sig(ex.rim_tips(crop, (30, 20), 0.3, 20, mask=m, clip=40.0, rim_test=False, batched=False))
            assert got[True] == got[False] and got[True], (seed, r)
    assert n_found > 100


@pytest.fixture(scope="module")
def ch0(render_seq):
    return render_seq("CH", 0)


@pytest.mark.slow  # (two pipelines on 55 rendered frames: ~1 min under load)
def test_pipeline_equal_on_a_render(ch0, switch, same_records, lockstep_run, area_calls):
    """The default pipeline on a rendered closing hand, two pipelines in lockstep (the speed22 switches
    off in one, on in the other): the trackers' 2-D points are bit-equal (lockstep_run), the records
    agree (same_records), and the compiled resize answered the extractor's shrinks."""
    from handmimic.io.sequence import Sequence

    recs, tracked, _ = lockstep_run(Sequence.open(ch0), switch)
    same_records(recs[True], recs[False], atol=1e-3)
    assert tracked > 40 and area_calls[0] > 500


def test_match_stack_scratch_is_per_thread():
    """normed_select's scratch stack is one per thread (parallel_views tracks the right view in a second
    thread: a shared one would be written by both views' searches at once), kept within a thread; and
    two threads' searches give the serial responses."""
    import threading

    shape = (5, 23, 29)
    mine = fastmatch._scratch(shape)
    assert fastmatch._scratch(shape) is mine
    other = []
    t = threading.Thread(target=lambda: other.append(fastmatch._scratch(shape)))
    t.start()
    t.join()
    assert other[0] is not mine and other[0].shape == shape
    rng = np.random.default_rng(9)
    jobs = []
    for i in range(8):
        img, tpl, *_ = _normed_args(rng)
        jobs.append((img, tpl, np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpl])))
    bad = []

    def work(sub):
        for _ in range(20):
            for img, tpl, want in sub:
                if not np.array_equal(fastmatch.match_stack(img, tpl), want):
                    bad.append(1)

    ts = [threading.Thread(target=work, args=(jobs[i::2],)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not bad
