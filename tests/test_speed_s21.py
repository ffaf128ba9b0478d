"""Session 21's equal-output speed-ups (``vision/speed21.py``): the two-view fold solve's depth search
compiled (``fold_search``: ``hand/fastfold.py``, with CPython's own ``math.hypot``), the IK rays'
per-view constants kept (``rays_cache``: ``Pipeline._rays``), the thumb's cap search and the template
search reused on an unchanged window (``caps_memo``: ``thumb.cap_tips``; ``crop_memo``:
``Extractor.extract_crop``; ``rim_memo``: ``Extractor.rim_tips``). Each side of each switch gives the same values
bit for bit: CPython's hypot on random and special inputs, the fold solve on constructed folded hands
(every prior variant the compiled path takes and the ones it leaves to Python), the rays on plain and
distorted rigs, the cap search and the template search on drawn hands (reused only while every input is
the same), and every call the default pipeline makes on a rendered closing hand."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from handmimic import pipeline
from handmimic.geometry.rig import Rig
from handmimic.hand import fastfold, fastik, ik
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.pipeline import Pipeline
from handmimic.vision import speed21

needs_numba = pytest.mark.skipif(not fastfold.HAVE_NUMBA, reason="numba absent: the Python loop only")


def test_switches_registered():
    from handmimic.vision import thumb

    from handmimic.vision import extract

    assert speed21.SWITCHES == {"fold_search": ik._FOLD_JIT, "rays_cache": pipeline._RAYS_CACHE,
                                "caps_memo": thumb._MEMO, "crop_memo": extract._CROP_MEMO,
                                "rim_memo": extract._RIM_MEMO}
    assert ik._FOLD_JIT[0] and pipeline._RAYS_CACHE[0]  # on
    assert not (thumb._MEMO[0] or extract._CROP_MEMO[0] or extract._RIM_MEMO[0])  # off (noisy frames: cost)
    assert speed21.DEFAULTS == {"fold_search": True, "rays_cache": True, "caps_memo": False, "crop_memo": False,
                                "rim_memo": False}


@pytest.fixture
def switch():
    """``switch(on)``: every speed21 switch on or off; each test starts with every switch on (the
    memories' tests set theirs off where they want the direct search) and the shipped states are
    restored after it."""
    speed21.use(True)
    yield lambda on: speed21.use(on)
    speed21.restore()
    fastik.use(True)


@needs_numba
def test_py_hypot_is_cpythons():
    rng = np.random.default_rng(5)
    n = 200_000
    xs = np.concatenate([rng.normal(0, 80, n), rng.uniform(-1, 1, n) * 10.0 ** rng.integers(-300, 300, n)])
    ys = np.concatenate([rng.normal(0, 80, n), rng.uniform(-1, 1, n) * 10.0 ** rng.integers(-300, 300, n)])
    ys[:n // 4] = xs[:n // 4] * rng.uniform(0.999, 1.001, n // 4)  # (near-equal legs)
    got = [fastfold.py_hypot(a, b) for a, b in zip(xs.tolist(), ys.tolist())]
    assert got == [math.hypot(a, b) for a, b in zip(xs.tolist(), ys.tolist())]  # bit for bit
    for a, b in ((0.0, 0.0), (-0.0, 3.0), (3.0, 4.0), (math.inf, math.nan), (math.nan, 1.0), (1.7e308, 1.7e308),
                 (-2.5, 0.0), (1e-300, 1e-300)):
        h, w = fastfold.py_hypot(a, b), math.hypot(a, b)
        assert h == w or (math.isnan(h) and math.isnan(w)), (a, b)
    # the two operations the kernel depends on: numba's hypot (libm) is NOT CPython's on these inputs,
    # which is why py_hypot exists (if this fails, libm changed: the test above still decides)
    assert np.any(np.hypot(xs, ys) != np.array([math.hypot(a, b) for a, b in zip(xs.tolist(), ys.tolist())]))


def _folded(seed, **kw):
    """A hand facing the camera with index, middle and ring folded (random near the fold prior's
    posture), a solver calibrated on it that saw the open hand, and each long tip's two camera rays
    (left camera at 0, right 60 mm along x, the tips moved by up to 2 mm: a miss between the rays)."""
    rng = np.random.default_rng(seed)
    params = HandParams()
    pose = HandPose.facing_camera(rng.uniform(350, 500), roll_deg=rng.uniform(-20, 20))
    cal = HandCalibration(params, pose.R, pose.t)
    model = HandModel(params)
    s = HandSolver(cal, IKConfig(**kw))
    s.solve(model.points(zero_joints(), pose))
    j = zero_joints()
    for f in ("index", "middle", "ring"):
        m, p = rng.uniform(40, 90), rng.uniform(50, 105)
        j[f"{f}_mcp_fe"], j[f"{f}_pip_fe"], j[f"{f}_dip_fe"] = m, p, p * 2.0 / 3.0
    pts = model.points(j, pose)
    rays = {}
    for f in ("index", "middle", "ring"):
        tip = np.asarray(pts[f], float) + rng.normal(0, 1.0, 3)
        c = {"left": np.zeros(3), "right": np.array([60.0, 0.0, 0.0])}
        rays[f] = {v: (c[v], (tip - c[v]) / np.linalg.norm(tip - c[v])) for v in c}
    return s, rays


def _fold_both(s, f, rays, target):
    out = []
    for on in (False, True):
        ik._FOLD_JIT[0] = on
        out.append(s._solve_fold_stereo(f, rays, s._wrist, target))
    ik._FOLD_JIT[0] = True
    return out


def _same_fold(a, b):
    assert (a is None) == (b is None)
    if a is not None:
        assert a[0] == b[0] and a[1] == b[1] and a[2] == b[2] and a[3] == b[3]
        assert np.array_equal(a[4], b[4])


@needs_numba
@pytest.mark.parametrize("kw", [{}, {"fold_prev_weight": 0.05}, {"fold_stereo_cap_mm": 3.0},
                                {"fold_stereo_miss_mm": None, "fold_prior_pip_gain": 1.0},
                                {"fold_prior_sum_share": 0.5}, {"fold_prior_depth_share": 0.3}])
def test_fold_search_gives_the_same_fold_solve(kw, switch):
    calls = {"fast": 0, "py": 0}
    orig = ik._fold_search_fast

    def count(*a):
        r = orig(*a)
        calls["fast" if r[2] >= 0 else "py"] += 1
        return r

    mp = pytest.MonkeyPatch()
    mp.setattr(ik, "_fold_search_fast", count)
    try:
        n = 0
        for seed in range(6):
            s, rays = _folded(seed, **kw)
            for f, r in rays.items():
                for target in ((None, 1.2, 1.5), (None, 0.6, 0.9)):
                    a, b = _fold_both(s, f, r, target)
                    assert a is not None
                    _same_fold(a, b)
                    n += 1
                # an inset chain (fold_tip_inset: _fold_inset swaps the finger's chain for the solve)
                full = s._long[f]
                s._long[f] = s._inset_long(f, 0.15)
                try:
                    _same_fold(*_fold_both(s, f, r, (None, 1.2, 1.5)))
                finally:
                    s._long[f] = full
    finally:
        mp.undo()
    shared = kw.get("fold_prior_sum_share") or kw.get("fold_prior_depth_share")
    assert calls == ({"fast": 0, "py": 0} if shared else {"fast": 2 * 6 * 3 * 3, "py": 0}), calls


@needs_numba
def test_fold_search_none_and_fallbacks(switch):
    s, rays = _folded(1)
    r = rays["middle"]
    # a ray pointing away (its MCP behind the camera): None on both sides
    back = {v: (o, -d) for v, (o, d) in r.items()}
    assert _fold_both(s, "middle", back, (None, 1.2, 1.5)) == [None, None]
    # one view only: None (the two-ray solve needs both)
    assert _fold_both(s, "middle", {"left": r["left"]}, (None, 1.2, 1.5)) == [None, None]
    # fastik off: the Python loop on both sides (the compiled search calls fastik's kernel)
    fastik.use(False)
    calls = []
    mp = pytest.MonkeyPatch()
    mp.setattr(ik, "_fold_search_fast", lambda *a: calls.append(1))
    try:
        a, b = _fold_both(s, "middle", r, (None, 1.2, 1.5))
    finally:
        mp.undo()
        fastik.use(True)
    _same_fold(a, b)
    assert not calls
    # a NaN target: the same NaN-driven choice (the first minimum) on both sides
    a, b = _fold_both(s, "middle", r, (None, math.nan, 1.5))
    assert a is not None and b is not None and a[2] == b[2] and np.array_equal(a[4], b[4], equal_nan=True)


@pytest.mark.parametrize("distort", [False, True])
def test_rays_cache_gives_the_same_rays(distort, switch):
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    if distort:
        D = np.array([-0.12, 0.05, 0.001, -0.002, 0.0])
        rig = dataclasses.replace(rig, D1=D, D2=0.7 * D)
    rig = dataclasses.replace(rig, K2=rig.K2 * np.array([[1.01, 0.0, 0.98], [0.0, 0.99, 1.02], [0.0, 0.0, 1.0]]))
    p = Pipeline(rig, None)
    rng = np.random.default_rng(2)
    for _ in range(20):
        uv = {f: {v: [float(x) for x in rng.uniform(0, 600, 2)] for v in ("left", "right")[:rng.integers(1, 3)]}
              for f in ("thumb", "index", "ring")}
        out = {}
        for on in (False, True):
            pipeline._RAYS_CACHE[0] = on
            out[on] = p._rays(uv)
        assert out[True].keys() == out[False].keys()
        for f in out[False]:
            assert out[True][f].keys() == out[False][f].keys()
            for v, (c, d) in out[False][f].items():
                c2, d2 = out[True][f][v]
                assert np.array_equal(c, c2) and np.array_equal(d, d2)  # bit for bit
    # the centre handed out is a copy: a caller's edit does not reach the next frame's rays
    r = p._rays({"index": {"right": [300.0, 200.0]}})
    r["index"]["right"][0][:] = 0.0
    assert np.array_equal(p._rays({"index": {"right": [300.0, 200.0]}})["index"]["right"][0], rig.camera_center("right"))
    # a new rig on the pipeline: its own constants, not the cached ones
    p.rig = Rig.ideal(640, 480, baseline_mm=90.0)
    got = p._rays({"index": {"right": [300.0, 200.0]}})["index"]["right"]
    pipeline._RAYS_CACHE[0] = False
    want = p._rays({"index": {"right": [300.0, 200.0]}})["index"]["right"]
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert got[0][0] == pytest.approx(90.0)
    # a malformed point: the same error either way
    for on in (False, True):
        pipeline._RAYS_CACHE[0] = on
        with pytest.raises(ValueError):
            p._rays({"index": {"left": [1.0, 2.0, 3.0]}})


@pytest.fixture(scope="module")
def ch0(render_seq):
    return render_seq("CH", 0)


@pytest.mark.slow  # (two pipelines on 55 rendered frames plus the replays: ~1-2 min under load)
def test_pipeline_calls_equal_on_a_render(ch0, switch, same_records, lockstep_run):
    """The default pipeline on a rendered closing hand, two pipelines in lockstep (the speed21 switches
    off in one, on in the other): each _solve_fold_stereo and _rays call of the switched-on pipeline
    gives the same answer bit for bit with the switches off (replayed on the same inputs), the trackers'
    2-D points are bit-equal, the records agree (same_records); both replaced steps ran."""
    from handmimic.io.sequence import Sequence

    from handmimic.vision import thumb

    from handmimic.vision import extract

    seen = {"fold": [], "rays": [], "caps": [], "crop": [], "rim": []}
    orig_rim = extract.Extractor.rim_tips

    def rim(self, c, origin, min_score=0.4, k=5, mask=None, clip=0.0, rim_test=True, batched=None):
        got = orig_rim(self, c, origin, min_score, k, mask, clip, rim_test, batched)
        if extract._RIM_MEMO[0]:
            extract._RIM_MEMO[0] = False
            want = orig_rim(self, c, origin, min_score, k, mask, clip, rim_test, batched)
            extract._RIM_MEMO[0] = True
            try:
                _same_caps(got, want)
                seen["rim"].append(True)
            except AssertionError:
                seen["rim"].append(False)
        return got
    orig_fold, orig_rays, orig_caps = HandSolver._solve_fold_stereo, Pipeline._rays, thumb.cap_tips
    orig_crop = extract.Extractor.extract_crop

    def crop(self, c, origin, invert=False):
        got = orig_crop(self, c, origin, invert)
        if extract._CROP_MEMO[0]:
            extract._CROP_MEMO[0] = False
            want = orig_crop(self, c, origin, invert)
            extract._CROP_MEMO[0] = True
            try:
                _same_caps(got, want)
                seen["crop"].append([x.peaks for x in got] == [x.peaks for x in want])
            except AssertionError:
                seen["crop"].append(False)
        return got

    def caps(tr, image, win, k=12, min_score=0.3):
        got = orig_caps(tr, image, win, k, min_score)
        if thumb._MEMO[0]:
            thumb._MEMO[0] = False
            want = orig_caps(tr, image, win, k, min_score)
            thumb._MEMO[0] = True
            try:
                _same_caps(got, want)
                seen["caps"].append(True)
            except AssertionError:
                seen["caps"].append(False)
        return got

    def fold(self, f, rays, w, target):
        got = orig_fold(self, f, rays, w, target)
        if ik._FOLD_JIT[0]:
            ik._FOLD_JIT[0] = False
            want = orig_fold(self, f, rays, w, target)  # (no fold_prior_adapt by default: no state)
            ik._FOLD_JIT[0] = True
            seen["fold"].append(got is None if want is None else (
                got is not None and got[:4] == want[:4] and np.array_equal(got[4], want[4])))
        return got

    def rays(self, uv):
        got = orig_rays(self, uv)
        if pipeline._RAYS_CACHE[0]:
            pipeline._RAYS_CACHE[0] = False
            want = orig_rays(self, uv)
            pipeline._RAYS_CACHE[0] = True
            seen["rays"].append(all(np.array_equal(got[f][v][k], want[f][v][k]) for f in want for v in want[f]
                                    for k in (0, 1)) and got.keys() == want.keys())
        return got

    seq = Sequence.open(ch0)
    mp = pytest.MonkeyPatch()
    mp.setattr(HandSolver, "_solve_fold_stereo", fold)
    mp.setattr(Pipeline, "_rays", rays)
    mp.setattr(thumb, "cap_tips", caps)
    mp.setattr(extract.Extractor, "extract_crop", crop)
    mp.setattr(extract.Extractor, "rim_tips", rim)
    try:
        recs, _, pipes = lockstep_run(seq, switch)
    finally:
        mp.undo()
    assert len(seen["fold"]) > 10 and all(seen["fold"]), seen["fold"]
    assert len(seen["rays"]) > 10 and all(seen["rays"]), len(seen["rays"])
    assert len(seen["caps"]) > 10 and all(seen["caps"]), seen["caps"]
    assert len(seen["crop"]) > 100 and all(seen["crop"]), seen["crop"].count(False)
    assert len(seen["rim"]) > 10 and all(seen["rim"]), seen["rim"].count(False)
    assert sum(len(getattr(t, "_cap_memo", ())) > 0 for t in (pipes[True].left_tracker, pipes[True].right_tracker))
    same_records(recs[True], recs[False])


def _cap_scene(seed=0):
    """A tracker-like object for thumb.cap_tips (a refined extractor of radius 9, a dark background at
    grey 40) and a 200 x 240 frame: a bright palm with three darker-rimmed caps on a dark background."""
    from types import SimpleNamespace

    import cv2

    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.extract import Extractor
    from handmimic.vision.segment import Background

    cfg = TrackerConfig()
    rng = np.random.default_rng(seed)
    img = np.full((200, 240), 12, np.uint8)
    cv2.ellipse(img, (120, 110), (80, 60), 0, 0, 360, 170, -1)
    for _ in range(3):
        c = (int(rng.integers(70, 170)), int(rng.integers(70, 150)))
        cv2.circle(img, c, 9, 120, 2)  # a cap's shading rim
    img = cv2.GaussianBlur(img, (3, 3), 0)
    tr = SimpleNamespace(cfg=cfg, hand=SimpleNamespace(polarity=1, contrast=150.0),
                         extractor=Extractor(cfg, 9.0, 1), bg=Background("dark", 40.0))
    return tr, img


def _same_caps(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert np.array_equal(x.uv, y.uv) and np.array_equal(x.direction, y.direction) and x.score == y.score
        assert np.array_equal(x.centroid, y.centroid) and (x.count, x.radius, x.rim) == (y.count, y.radius, y.rim)


def test_caps_memo_reuses_only_an_unchanged_search(switch):
    from handmimic.vision import thumb

    tr, img = _cap_scene()
    win = (30, 20, 210, 190)
    runs = []
    orig = thumb._cap_tips
    mp = pytest.MonkeyPatch()
    mp.setattr(thumb, "_cap_tips", lambda *a: runs.append(a[2]) or orig(*a))
    try:
        thumb._MEMO[0] = False
        want = thumb.cap_tips(tr, img, win, k=20, min_score=0.3)
        assert len(want) >= 2 and len(runs) == 1
        thumb._MEMO[0] = True
        first = thumb.cap_tips(tr, img, win, k=20, min_score=0.3)  # (searched: its bytes remembered)
        second = thumb.cap_tips(tr, img.copy(), win, k=20, min_score=0.3)  # (searched: its candidates kept)
        assert len(runs) == 3
        again = thumb.cap_tips(tr, img.copy(), win, k=20, min_score=0.3)  # the same pixels a third time: reused
        assert len(runs) == 3
        for got in (first, second, again):
            _same_caps(got, want)
        # the candidates handed out are copies: moving one does not move the remembered one
        again[0].uv += 5.0
        again[0].direction[:] = 0.0
        second[1].uv[:] = 0.0
        _same_caps(thumb.cap_tips(tr, img, win, k=20, min_score=0.3), want)
        assert len(runs) == 3
        # a pixel outside the window changed: the window's search is reused
        out = img.copy()
        out[5, 5] = 255
        n = len(runs)
        _same_caps(thumb.cap_tips(tr, out, win, k=20, min_score=0.3), want)
        assert len(runs) == n
        # anything else changed: searched again, and the answer is the direct search's
        moved = img.copy()
        moved[100, 100] += 1  # one pixel of the window
        for args, kw in (((tr, moved, win), {}), ((tr, img, (31, 20, 210, 190)), {}), ((tr, img, win), {"k": 5}),
                         ((tr, img, win), {"min_score": 0.5})):
            n = len(runs)
            kw = {"k": 20, "min_score": 0.3, **kw}
            got = thumb.cap_tips(*args, **kw)
            assert len(runs) == n + 1
            thumb._MEMO[0] = False
            _same_caps(got, thumb.cap_tips(*args, **kw))
            thumb._MEMO[0] = True
        # another background threshold or hand contrast: searched again
        from handmimic.vision.segment import Background
        for change in ("bg", "contrast"):
            if change == "bg":
                tr.bg = Background("dark", 60.0)
            else:
                tr.hand.contrast = 90.0
            n = len(runs)
            got = thumb.cap_tips(tr, img, win, k=20, min_score=0.3)
            assert len(runs) == n + 1
            thumb._MEMO[0] = False
            _same_caps(got, thumb.cap_tips(tr, img, win, k=20, min_score=0.3))
            thumb._MEMO[0] = True
        assert len(tr._cap_memo) == thumb._MEMO_N  # (the last four kept)
    finally:
        mp.undo()


def test_crop_memo_reuses_only_an_unchanged_search(switch):
    import cv2

    from handmimic.vision import extract
    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.extract import Extractor

    img = np.full((160, 160), 10, np.uint8)
    cv2.rectangle(img, (70, 60), (90, 160), 180, -1)  # a finger pointing up, its end a half disc
    cv2.circle(img, (80, 60), 10, 180, -1)
    cv2.rectangle(img, (30, 90), (44, 160), 170, -1)
    cv2.circle(img, (37, 90), 7, 170, -1)
    img = cv2.GaussianBlur(img, (5, 5), 0)
    ex = Extractor(TrackerConfig(), 10.0, 1)
    runs = []
    orig = Extractor._extract_crop
    mp = pytest.MonkeyPatch()
    mp.setattr(Extractor, "_extract_crop", lambda self, *a: runs.append(a[1]) or orig(self, *a))

    def direct(crop, origin, invert=False):
        extract._CROP_MEMO[0] = False
        try:
            return ex.extract_crop(crop, origin, invert)
        finally:
            extract._CROP_MEMO[0] = True

    try:
        crop = img[20:140, 10:130]
        want = direct(crop, (10, 20))
        assert len(want) >= 1 and len(runs) == 1
        first = ex.extract_crop(crop, (10, 20))  # (searched: its bytes remembered)
        second = ex.extract_crop(crop.copy(), (10, 20))  # (searched again: its candidates remembered)
        assert len(runs) == 3
        again = ex.extract_crop(crop.copy(), (10, 20))  # the same pixels a third time: reused
        assert len(runs) == 3
        for got in (first, second, again):
            _same_caps(got, want)
            assert [c.peaks for c in got] == [c.peaks for c in want]
        # refine / reorient move a candidate in place: the remembered one stays
        ex.refine(again[0])
        again[0].uv += 3.0
        second[0].direction[:] = 0.0
        _same_caps(ex.extract_crop(crop, (10, 20)), want)
        assert len(runs) == 3
        moved = crop.copy()
        moved[60, 60] += 1
        for args in ((moved, (10, 20)), (crop, (11, 20)), (crop, (10, 20), True), (img[20:139, 10:130], (10, 20))):
            n = len(runs)
            got = ex.extract_crop(*args)
            assert len(runs) == n + 1
            _same_caps(got, direct(*args))
        # the edge test's contrast lowered (the tracker's fold search does, for a while): searched again
        keep = ex.min_contrast
        ex.min_contrast = 40.0
        n = len(runs)
        got = ex.extract_crop(crop, (10, 20))
        assert len(runs) == n + 1
        _same_caps(got, direct(crop, (10, 20)))
        ex.min_contrast = keep
        assert len(ex._crop_memo) <= extract._CROP_MEMO_N
        # another extractor (another radius): its own memory, its own answer
        ex2 = Extractor(TrackerConfig(), 7.0, 1)
        n = len(runs)
        got = [ex2.extract_crop(crop, (10, 20)) for _ in range(3)][-1]
        assert len(runs) == n + 2 and len(got) >= 1
        extract._CROP_MEMO[0] = False
        _same_caps(got, ex2.extract_crop(crop, (10, 20)))
    finally:
        extract._CROP_MEMO[0] = True
        mp.undo()


def test_rim_memo_reuses_only_an_unchanged_search(switch):
    from handmimic.vision import extract
    from handmimic.vision.extract import Extractor

    tr, img = _cap_scene(1)
    ex = tr.extractor
    crop, origin = img[20:190, 30:210], (30, 20)
    mask = crop > 40
    runs = []
    orig = Extractor._rim_tips
    mp = pytest.MonkeyPatch()
    mp.setattr(Extractor, "_rim_tips", lambda self, *a: runs.append(a[1]) or orig(self, *a))

    def direct(*a, **kw):
        extract._RIM_MEMO[0] = False
        try:
            return ex.rim_tips(*a, **kw)
        finally:
            extract._RIM_MEMO[0] = True

    try:
        for kw in ({"min_score": 0.3, "k": 20, "mask": mask, "clip": 40.0, "rim_test": False, "batched": False},
                   {"min_score": 0.2, "mask": mask}, {"min_score": 0.2}):  # (cap_tips', thumb_rim's, no mask)
            want = direct(crop, origin, **kw)
            assert len(want) >= 1
            n = len(runs)
            got = [ex.rim_tips(crop.copy(), origin, **kw) for _ in range(3)]
            assert len(runs) == n + 2  # the third search reused
            for g in got:
                _same_caps(g, want)
            got[2][0].uv[:] = 0.0
            _same_caps(ex.rim_tips(crop, origin, **kw), want)
            assert len(runs) == n + 2
        kw = {"min_score": 0.2, "mask": mask}
        m2 = mask.copy()
        m2[50, 50] = ~m2[50, 50]
        c2 = crop.copy()
        c2[80, 80] += 1
        for args, kw2 in (((c2, origin), kw), ((crop, (31, 20)), kw), ((crop, origin), {**kw, "mask": m2}),
                          ((crop, origin), {**kw, "k": 3}), ((crop, origin), {**kw, "clip": 30.0})):
            n = len(runs)
            got = ex.rim_tips(*args, **kw2)
            assert len(runs) == n + 1
            _same_caps(got, direct(*args, **kw2))
        keep = ex.min_contrast  # (the rim test reads it)
        ex.min_contrast = 60.0
        n = len(runs)
        got = ex.rim_tips(crop, origin, **kw)
        assert len(runs) == n + 1
        _same_caps(got, direct(crop, origin, **kw))
        ex.min_contrast = keep
        assert len(ex._rim_memo) == extract._RIM_MEMO_N
    finally:
        mp.undo()
