"""Session 21's equality check of vision/speed21.py: the default pipeline with every speed21 switch on, on
sequences, every ``Extractor.rim_tips``, ``Extractor.extract_crop``, ``thumb.cap_tips``, ``HandSolver._solve_fold_stereo`` and ``Pipeline._rays`` call replayed with its switch
off on the same inputs and compared bit for bit (one pipeline, one process).

    .venv/bin/python benchmarks/eq_speed21.py SEQDIR...

Prints the running counts after each sequence (rim: Extractor.rim_tips calls, rim_hit: those rim_memo
answered, rim_bad: those that differ; crop: Extractor.extract_crop calls, crop_hit: those
crop_memo answered, crop_bad: calls whose candidates differ; caps: cap_tips calls, caps_hit: those caps_memo
answered from its memory, caps_bad: calls whose candidates differ; fold: calls, fold_none: None answers, fold_bad: calls
that differ, fold_fast: ray searches the compiled path ran, fold_py: those it left to Python; rays:
calls, rays_n: rays compared, rays_bad).
"""
import sys, copy
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
import numpy as np, cv2; cv2.setNumThreads(1)
from handmimic.io.sequence import Sequence
from handmimic.pipeline import Pipeline
from handmimic import pipeline as _pl
from handmimic.hand import ik
from handmimic.vision import speed21
speed21.use(True)  # (the memories are off by default: every speed21 switch on, each call replayed with it off)
from handmimic.vision import thumb
from handmimic.vision import extract
st = {"rim": 0, "rim_hit": 0, "rim_bad": 0, "crop": 0, "crop_hit": 0, "crop_bad": 0, "caps": 0, "caps_hit": 0, "caps_bad": 0, "fold": 0, "fold_none": 0, "fold_bad": 0, "fold_fast": 0, "fold_py": 0, "rays": 0, "rays_n": 0, "rays_bad": 0}
of, orays, ofast = ik.HandSolver._solve_fold_stereo, Pipeline._rays, ik._fold_search_fast


def fast(*a, **k):
    r = ofast(*a, **k)
    st["fold_fast" if r[2] >= 0 else "fold_py"] += 1
    return r


def same(a, b):
    if a is None or b is None:
        return a is None and b is None
    q1, own1, it1, v1, tip1 = a
    q2, own2, it2, v2, tip2 = b
    return tuple(q1) == tuple(q2) and own1 == own2 and it1 == it2 and v1 == v2 and np.array_equal(tip1, tip2)


def fold(self, f, rays, w, target):
    keep = copy.deepcopy(self.__dict__.get("_adapt"))  # (fold_prior_adapt's run: restored for the replay)
    ik._FOLD_JIT[0] = False
    want = of(self, f, rays, w, target)
    ik._FOLD_JIT[0] = True
    if keep is None:
        self.__dict__.pop("_adapt", None)
    else:
        self._adapt = keep
    got = of(self, f, rays, w, target)
    st["fold"] += 1; st["fold_none"] += want is None; st["fold_bad"] += not same(got, want)
    return got


def rays(self, uv):
    got = orays(self, uv)
    _pl._RAYS_CACHE[0] = False
    want = orays(self, uv)
    _pl._RAYS_CACHE[0] = True
    st["rays"] += 1
    for f, views in want.items():
        for v, (c, d) in views.items():
            st["rays_n"] += 1
            g = got.get(f, {}).get(v)
            st["rays_bad"] += g is None or not (np.array_equal(g[0], c) and np.array_equal(g[1], d))
    st["rays_bad"] += sum(len(v) for v in got.values()) != sum(len(v) for v in want.values())
    return got


ocaps, omemo = thumb.cap_tips, thumb._cap_tips_memo


def memo(tr, image, win, k, min_score):
    n0 = len(getattr(tr, "_cap_memo", []) or [])
    m0 = list(getattr(tr, "_cap_memo", []) or [])
    got = omemo(tr, image, win, k, min_score)
    st["caps_hit"] += len(tr._cap_memo) == n0 and all(a is b for a, b in zip(tr._cap_memo, m0))
    return got


def caps(tr, image, win, k=12, min_score=0.3):
    got = ocaps(tr, image, win, k, min_score)
    thumb._MEMO[0] = False
    want = ocaps(tr, image, win, k, min_score)
    thumb._MEMO[0] = True
    st["caps"] += 1
    st["caps_bad"] += len(got) != len(want) or not all(
        np.array_equal(a.uv, b.uv) and np.array_equal(a.direction, b.direction) and a.score == b.score
        and np.array_equal(a.centroid, b.centroid) and (a.count, a.radius, a.edge_found, a.strength, a.refined,
                                                       a.rim, a.inset, a.inverted) ==
        (b.count, b.radius, b.edge_found, b.strength, b.refined, b.rim, b.inset, b.inverted) for a, b in zip(got, want))
    return got


def same_cands(got, want):
    return len(got) == len(want) and all(
        np.array_equal(a.uv, b.uv) and np.array_equal(a.direction, b.direction) and a.score == b.score
        and np.array_equal(a.centroid, b.centroid) and (a.count, a.radius, a.edge_found, a.strength, a.refined,
                                                       a.rim, a.inset, a.inverted) ==
        (b.count, b.radius, b.edge_found, b.strength, b.refined, b.rim, b.inset, b.inverted)
        and a.peaks == b.peaks and ((a._img is None and b._img is None) or np.array_equal(a._img, b._img))
        and ((a._origin is None and b._origin is None) or np.array_equal(a._origin, b._origin)) for a, b in zip(got, want))


ocrop, ocmemo = extract.Extractor.extract_crop, extract.Extractor._extract_crop


def crop(self, c, origin, invert=False):
    n0 = [0]

    def inner(s2, *a):
        n0[0] += 1
        return ocmemo(s2, *a)

    extract.Extractor._extract_crop = inner
    try:
        got = ocrop(self, c, origin, invert)
    finally:
        extract.Extractor._extract_crop = ocmemo
    extract._CROP_MEMO[0] = False
    want = ocrop(self, c, origin, invert)
    extract._CROP_MEMO[0] = True
    st["crop"] += 1; st["crop_hit"] += n0[0] == 0; st["crop_bad"] += not same_cands(got, want)
    return got


orim, ormemo = extract.Extractor.rim_tips, extract.Extractor._rim_tips


def rim(self, c, origin, min_score=0.4, k=5, mask=None, clip=0.0, rim_test=True, batched=None):
    n0 = [0]

    def inner(s2, *a):
        n0[0] += 1
        return ormemo(s2, *a)

    extract.Extractor._rim_tips = inner
    try:
        got = orim(self, c, origin, min_score, k, mask, clip, rim_test, batched)
    finally:
        extract.Extractor._rim_tips = ormemo
    extract._RIM_MEMO[0] = False
    want = orim(self, c, origin, min_score, k, mask, clip, rim_test, batched)
    extract._RIM_MEMO[0] = True
    st["rim"] += 1; st["rim_hit"] += n0[0] == 0; st["rim_bad"] += not same_cands(got, want)
    return got


extract.Extractor.extract_crop = crop
extract.Extractor.rim_tips = rim
thumb.cap_tips = caps; thumb._cap_tips_memo = memo
ik.HandSolver._solve_fold_stereo = fold; Pipeline._rays = rays; ik._fold_search_fast = fast
n = 0
for d in sys.argv[1:]:
    s = Sequence.open(d); p = Pipeline(s.rig, None)
    for f in s.frames(): p.process(f); n += 1
    print(d, st, flush=True)
print("frames", n, st)
