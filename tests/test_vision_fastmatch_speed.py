"""Session 8 speed work: the two-pass normalisation kernel (``fastmatch._normed_fast``) gives
``_normed``'s values (and so cv2.matchTemplate's TM_CCOEFF_NORMED), flat windows and the 1.125
clamp included; ``fold_idle_folding`` spares fold searches and keeps the folded tip.
Ground truth: cv2.matchTemplate itself, and the rendered I seed 0 (the index folds over the palm)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import fastmatch
from handmimic.vision.config import TrackerConfig

pytestmark = pytest.mark.skipif(not fastmatch.HAVE_NUMBA, reason="needs numba")


def _image(rng, h, w, flat=0):
    """A textured float32 image with a bright disc and, ``flat`` > 0, a flat square of that side
    at the top left (a zero-deviation window)."""
    img = cv2.GaussianBlur(rng.uniform(0, 255, (h, w)).astype(np.float32), (0, 0), 1.5)
    img[:flat, :flat] = 97.0  # flat: OpenCV's flat-window rule scores 0 there
    yy, xx = np.mgrid[:h, :w]
    img[(yy - 2 * h // 3) ** 2 + (xx - 2 * w // 3) ** 2 < (min(h, w) // 6) ** 2] += 60.0
    return img


@pytest.mark.parametrize("h,w,n,T", [(32, 30, 13, 5), (70, 64, 23, 8), (21, 21, 21, 2)])
def test_normed_fast_equals_normed_and_cv2(h, w, n, T):
    rng = np.random.default_rng(h * 100 + n)
    img = _image(rng, h, w, flat=n + 1 if h - n + 1 > 1 else 0)
    tpls = [cv2.GaussianBlur(rng.uniform(-1, 1, (n, n)).astype(np.float32), (0, 0), 1.0) for _ in range(T)]
    tpls[0] = img[h - n:, w - n:].copy()  # one template cut from the image: a perfect match there (the clamp)
    _, tm, tn = fastmatch._stats(tpls)
    cc = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCORR) for t in tpls])
    s1, s2 = cv2.integral2(img, sdepth=cv2.CV_64F)
    ref = fastmatch._normed(cc.copy(), s1, s2, tm, tn, n, np.empty_like(cc))
    new = fastmatch._normed_fast(cc.copy(), s1, s2, tm, tn, n, np.empty_like(cc))
    assert np.isfinite(new).all()
    np.testing.assert_allclose(new, ref, rtol=0, atol=1e-6)
    want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpls])
    np.testing.assert_allclose(new, want, rtol=0, atol=1e-4)
    assert float(new[0, -1, -1]) > 0.999  # the template's own place
    if h - n + 1 > 1:
        assert float(np.abs(new[:, 0, 0]).max()) == 0.0  # the flat window


def test_match_stack_uses_the_fast_kernel_in_place():
    rng = np.random.default_rng(3)
    img = _image(rng, 40, 44)
    tpls = [cv2.GaussianBlur(rng.uniform(-1, 1, (15, 15)).astype(np.float32), (0, 0), 1.0) for _ in range(4)]
    out = np.empty((4, 26, 30), np.float32)
    got = fastmatch.match_stack(img, tpls, out)
    assert got is out
    want = np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in tpls])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-4)


def test_fold_idle_folding_key():
    assert TrackerConfig().fold_idle_folding is False
    assert TrackerConfig.from_dict({"fold_idle_folding": True}).fold_idle_folding is True
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"fold_idle_foldng": True})


@pytest.fixture(scope="module")
def closing_index(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence
    return generate_sequence("I", 0, tmp_path_factory.mktemp("fold_idle_folding") / "I_s0", frames=45,
                             mono=True, antialias=0, progress=False)


def _run(path, cfg, monkeypatch):
    """Track the left view; (last result, its truth, searches of a folding finger made)."""
    from handmimic.io.sequence import Sequence
    from handmimic.vision.tracker import FingertipTracker

    n = [0]
    cand = FingertipTracker._fold_candidate

    def counted(self, image, name, pred, palm, lost=False, settle=False):
        n[0] += not (lost or settle)
        return cand(self, image, name, pred, palm, lost, settle)

    monkeypatch.setattr(FingertipTracker, "_fold_candidate", counted)
    seq = Sequence.open(path)
    tr = FingertipTracker(cfg)
    res = None
    for fr in seq:
        res = tr.update(fr.left)
    monkeypatch.undo()
    return res, seq.truth[-1], n[0]


def test_fold_idle_folding_spares_searches_and_keeps_the_tips(closing_index, monkeypatch):
    off, truth, n_off = _run(closing_index, TrackerConfig(), monkeypatch)
    on, _, n_on = _run(closing_index, TrackerConfig(fold_idle_folding=True), monkeypatch)
    assert n_on < n_off
    for res in (off, on):
        assert res.state == "tracking"
        for k in ("index", "middle", "ring", "thumb"):
            p, q = res.points[k], truth["points"][k]["left"]
            assert p is not None and float(np.hypot(p[0] - q[0], p[1] - q[1])) < 4.0, k
