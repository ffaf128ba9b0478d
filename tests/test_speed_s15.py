"""Session 15's equal-output speed-ups give the very floats of the code they replace."""

import copy
import math

import cv2
import numpy as np
import pytest

from handmimic.vision.config import TrackerConfig
from handmimic.vision import extract as ex
from handmimic.vision import fastmatch, fastrefine

pytestmark = pytest.mark.skipif(not fastmatch.enabled(), reason="needs numba")


def _both(extr, cand, refine=ex.Extractor.refine):
    """(fused result, Python result) of Extractor.refine on copies of ``cand``."""
    a, b = copy.copy(cand), copy.copy(cand)
    fastrefine._ON[0] = True
    refine(extr, a)
    fastrefine._ON[0] = False
    try:
        refine(extr, b)
    finally:
        fastrefine._ON[0] = True
    return a, b


def test_self_check_picks_numpy_dot():
    """fastrefine's replayed 2-vector dot is NumPy's on this machine (else the fused refine is off)."""
    fastrefine.warm()
    assert fastrefine._DOT[0] in (0, 1)
    rng = np.random.default_rng(7)
    for x in rng.normal(size=(2000, 4)) * 30:
        assert fastrefine._dot(*(float(v) for v in x), fastrefine._DOT[0]) == np.array(x[:2]).dot(np.array(x[2:]))
    for r in rng.uniform(0.5, 60, 300):
        for a, b in ((-0.5 * r, 3.0 * r + 0.5), (-2.5 * r, 2.5 * r + 0.5)):
            assert np.array_equal(fastrefine._arange(a, b, 0.5), np.arange(a, b, 0.5))


def test_fused_refine_equals_python_refine():
    """Extractor.refine through the compiled loop moves every candidate exactly as its Python code:
    finger ends (a blurred bright disc and bar, tilted, noisy) from many start points, directions and
    radii, the axis turned on some (the second pass), edges missing on others."""
    fastrefine.warm()
    rng = np.random.default_rng(15)
    n = turned = lost = 0
    for k in range(400):
        img = np.zeros((70, 70), np.float32)
        ang = rng.uniform(-0.6, 0.6)
        tip = np.array([35.0, 22.0])
        ax = np.array([math.sin(ang), math.cos(ang)])
        rr = float(rng.uniform(5, 10))
        cv2.circle(img, (int(tip[0]), int(tip[1])), int(rr), 180.0, -1)
        end = tip + 60 * ax
        cv2.line(img, (int(tip[0]), int(tip[1])), (int(end[0]), int(end[1])), 180.0, int(2 * rr))
        img = cv2.GaussianBlur(img + rng.normal(0, 3, img.shape).astype(np.float32), (0, 0), 1.2)
        extr = ex.Extractor(TrackerConfig(method="refined"), radius=float(rng.uniform(5, 10)))
        extr.min_contrast = float(rng.choice([6.0, 12.0]))
        a = rng.uniform(0, 2 * math.pi) if k % 4 == 0 else -math.pi / 2 + ang + rng.normal(0, 0.4)
        d = np.array([math.cos(a), math.sin(a)])
        o = np.array([float(rng.integers(0, 400)), float(rng.integers(0, 300))])
        uv = tip + rng.normal(0, 3, 2) + o
        cand = ex.Candidate(uv=uv, direction=d, score=0.5, count=3, radius=extr.radius, centroid=uv.copy(),
                            edge_found=True, _img=img, _origin=o)
        got, want = _both(extr, cand)
        assert np.array_equal(got.uv, want.uv) and np.array_equal(got.direction, want.direction)
        assert got.radius == want.radius and got.refined and want.refined
        n += 1
        turned += not np.array_equal(want.direction, d)
        lost += np.array_equal(want.uv, uv)
    assert n == 400 and turned > 50 and lost > 5  # (both passes and the missing-edge exits were taken)


def test_fused_refine_on_a_rendered_sequence(render_seq):
    """Every refine call of the pipeline on a rendered TIMR sequence: the compiled loop's result is the
    Python code's, bit for bit (and the fused path is taken)."""
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline

    seq = Sequence.open(render_seq("TIMR", 0, frames=40))
    orig = ex.Extractor.refine
    seen = {"n": 0, "bad": 0}

    def w(self, cand):
        if not cand.refined and cand._img is not None and self.refined:
            got, want = _both(self, cand, orig)
            seen["n"] += 1
            seen["bad"] += not (np.array_equal(got.uv, want.uv) and np.array_equal(got.direction, want.direction)
                                and got.radius == want.radius)
        return orig(self, cand)

    ex.Extractor.refine = w
    try:
        p = Pipeline(seq.rig)
        for f in seq.frames():
            p.process(f)
    finally:
        ex.Extractor.refine = orig
    assert seen["n"] > 200 and seen["bad"] == 0


def test_fused_candidate_equals_python_candidate():
    """Extractor._candidate through the compiled tail gives the very candidate of its Python code,
    on every window extraction of rendered-looking finger ends (a blurred disc and bar at random
    places, radii and tilts), inverted too."""
    fastrefine.warm()
    rng = np.random.default_rng(16)
    n = edges = 0
    for k in range(150):
        img = np.full((48, 48), 20, np.uint8)
        tip = rng.uniform(12, 36, 2)
        rr = float(rng.uniform(4, 9))
        ang = rng.uniform(-1.0, 1.0)
        end = tip + 60 * np.array([math.sin(ang), math.cos(ang)])
        cv2.circle(img, (int(tip[0]), int(tip[1])), int(rr), 190, -1)
        cv2.line(img, (int(tip[0]), int(tip[1])), (int(end[0]), int(end[1])), 190, int(2 * rr))
        img = np.clip(img + rng.normal(0, 4, img.shape), 0, 255).astype(np.uint8)
        extr = ex.Extractor(TrackerConfig(method="refined"), radius=rr)
        o = (int(rng.integers(0, 500)), int(rng.integers(0, 400)))
        for inv in (False, True):
            fastrefine._CAND[0] = True
            got = extr.extract_crop(img, o, invert=inv)
            fastrefine._CAND[0] = False
            try:
                want = extr.extract_crop(img, o, invert=inv)
            finally:
                fastrefine._CAND[0] = True
            assert len(got) == len(want)
            for a, b in zip(got, want):
                for f in ("uv", "direction", "centroid"):
                    assert np.array_equal(getattr(a, f), getattr(b, f)), f
                assert (a.edge_found, a.strength, a.score, a.count) == (b.edge_found, b.strength, b.score, b.count)
                n += 1
                edges += a.edge_found
    assert n > 150 and 0 < edges < n  # (both the edge and the no-edge exits were taken)
