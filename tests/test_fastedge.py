"""vision/fastedge.py (session 18): grey_wall_clean_edge's outline growth, gap opening and rim_edge unmixing
compiled give the same masks and flattened frames as the NumPy code (``fastwall._ON`` off), kernel by kernel
on random masks (the frame's border included: the unmixing's reflected windows) and through
``grey_wall.flatten`` with every key combination that reaches them, on constructed scenes and a rendered
noise-free wall sequence."""

import itertools

import cv2
import numpy as np
import pytest

from handmimic._numba import HAVE_NUMBA
from handmimic.vision import fastedge, fastwall, grey_wall, wall_rim
from handmimic.vision.segment import _robust_std, wall_model, wall_model_u8

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba")

FLAT_KEYS = ("noise_trim", "outline", "gaps", "rim_edge", "ring_grow", "unmix")


def _numpy(f, *a, **k):
    try:
        fastwall._ON[0] = False
        return f(*a, **k)
    finally:
        fastwall._ON[0] = True


def _s17(f, *a, **k):
    """fastwall's compiled mask with session 17's NumPy outline / gaps / unmix_edge (speed18 switch off)."""
    try:
        fastedge._ON[0] = False
        assert not fastedge.enabled() and fastwall.enabled()
        return f(*a, **k)
    finally:
        fastedge._ON[0] = True


def _hand(rng, h=200, w=260, noise=0.0, border=True):
    """A grey-140 wall with shaded blobs (bright insides, rims through the wall's level and darker), wall-grey
    wedges between them (the gaps' case), and, ``border``, one blob through the frame's left and bottom edges."""
    img = np.full((h, w), 140.0)
    yy, xx = np.mgrid[:h, :w]
    for _ in range(5):
        cy, cx = rng.uniform(20, h - 20), rng.uniform(20, w - 20)
        r = rng.uniform(10, 30)
        rr = np.hypot(yy - cy, (xx - cx) * rng.uniform(0.5, 1.5)) / r
        inside = rr < 1.0
        img[inside] = (rng.uniform(40, 90) + rng.uniform(80, 140) * np.sqrt(1.0 - rr[inside]))
        # antialiased edge: a 1 px band between hand and wall
        band = (rr >= 1.0) & (rr < 1.0 + 1.0 / r)
        img[band] = 0.5 * (img[band] + rng.uniform(30, 200))
    for _ in range(3):  # wedges of the wall's grey exactly
        y0, x0 = int(rng.integers(10, h - 40)), int(rng.integers(10, w - 20))
        img[y0:y0 + int(rng.integers(4, 30)), x0:x0 + int(rng.integers(2, 6))] = 140.0
    if border:
        img[: h // 2, :25] = np.linspace(210, 60, 25)[None, :]
        img[h - 15:, 80:150] = 70.0
    img = img + rng.normal(0, noise, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def _random_mask(rng, h, w):
    m = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), rng.uniform(1.0, 4.0))
    return m > np.quantile(m, rng.uniform(0.3, 0.8))


def test_grow_outline_is_numpys():
    rng = np.random.default_rng(1)
    grew = 0
    for t in range(200):
        h, w = int(rng.integers(3, 50)), int(rng.integers(3, 50))
        m = _random_mask(rng, h, w)
        model = rng.integers(100, 180, (h, w)).astype(np.uint8)
        g = np.clip(model.astype(int) + rng.integers(-4, 5, (h, w)) * (rng.random((h, w)) < 0.6), 0, 255)
        g = g.astype(np.uint8)
        sig = float(rng.choice([0.0, 0.3, 0.9999999, 1.2]))
        want = grey_wall._grow_outline(m.copy(), g.astype(np.float32) - model.astype(np.float32), sig)
        got = fastedge.grow_outline(m, g, model, sig)
        assert np.array_equal(got, want)
        grew += int((want & ~m).sum())
    assert grew > 1000


def test_open_gaps_is_numpys():
    rng = np.random.default_rng(2)
    opened = 0
    for t in range(300):
        h, w = int(rng.integers(2, 50)), int(rng.integers(2, 50))
        m = _random_mask(rng, h, w) | (rng.random((h, w)) < 0.1)
        model = np.full((h, w), 140, np.uint8)
        lvl = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 1.5) > rng.uniform(0.4, 0.6)
        g = np.where(lvl, 140, rng.choice([138, 139, 141, 150], (h, w))).astype(np.uint8)
        want = grey_wall._open_gaps(m.copy(), g.astype(np.float32) - model.astype(np.float32))
        got = fastedge.open_gaps(m, g, model)
        assert np.array_equal(got, want)
        opened += int((m & ~want).sum())
    assert opened > 500


@pytest.mark.parametrize("seed", range(4))
def test_unmix_edge_is_numpys(seed):
    """Random masks over a random frame (the mask through the frame's border on half of them), the
    frame's wall model given or made: the same uint8 frame as wall_rim's NumPy code."""
    rng = np.random.default_rng(10 + seed)
    changed = 0
    for t in range(40):
        h, w = int(rng.integers(5, 80)), int(rng.integers(5, 80))
        g = rng.integers(0, 256, (h, w)).astype(np.uint8)
        if t % 2:
            g = cv2.GaussianBlur(g, (0, 0), 2.0)
        m = _random_mask(rng, h, w)
        if t % 4 < 2:  # not on the border
            m[:4], m[-4:], m[:, :4], m[:, -4:] = False, False, False, False
        out0 = np.where(m, g, 0).astype(np.uint8)
        want = out0.copy()
        _numpy(wall_rim.unmix_edge, want, m, g)
        got = out0.copy()
        wall_rim.unmix_edge(got, m, g, wall_model_u8(g) if t % 3 else None)
        assert np.array_equal(got, want)
        changed += int((want != out0).sum())
    assert changed > 1000


def test_a_tiny_or_empty_mask():
    g = np.full((4, 4), 120, np.uint8)
    for m in (np.zeros((4, 4), bool), np.eye(4, dtype=bool)):
        want, got = np.where(m, g, 0).astype(np.uint8), np.where(m, g, 0).astype(np.uint8)
        _numpy(wall_rim.unmix_edge, want, m, g)
        wall_rim.unmix_edge(got, m, g)
        assert np.array_equal(got, want)
    g = np.array([[30, 200], [140, 90]], np.uint8)  # a box under 3 px: wall_rim's own code
    for m in (np.eye(2, dtype=bool), np.ones((2, 2), bool)):
        want, got = np.where(m, g, 0).astype(np.uint8), np.where(m, g, 0).astype(np.uint8)
        _numpy(wall_rim.unmix_edge, want, m, g)
        wall_rim.unmix_edge(got, m, g)
        assert np.array_equal(got, want)


def test_the_parts_are_the_wall_model_and_raw_sigma():
    img = _hand(np.random.default_rng(5), noise=2.0)
    for outline in (False, True):
        mb, box, model, sd = fastwall.hand_mask_parts(img, outline=outline)
        assert np.array_equal(model.astype(np.float32), wall_model(img))
        raw = img.astype(np.float32) - wall_model(img)
        assert (sd is None) if not outline else sd == _robust_std(raw[::4, ::4])


@pytest.mark.parametrize("seed", range(4))
def test_flatten_with_every_key_is_numpys(seed):
    rng = np.random.default_rng(20 + seed)
    img = _hand(rng, noise=[0.0, 0.0, 2.0, 8.0][seed], border=seed % 2 == 0)
    for vals in itertools.product([False, True], repeat=len(FLAT_KEYS)):
        kw = dict(zip(FLAT_KEYS, vals))
        mk = {k: kw[k] for k in ("noise_trim", "outline", "gaps", "ring_grow")}
        a, ma = _numpy(grey_wall.flatten, img, **kw), _numpy(grey_wall.hand_mask, img, **mk)
        b, mb = grey_wall.flatten(img, **kw), grey_wall.hand_mask(img, **mk)
        c, mc = _s17(grey_wall.flatten, img, **kw), _s17(grey_wall.hand_mask, img, **mk)
        assert np.array_equal(ma, mb) and np.array_equal(mc, mb), kw
        assert np.array_equal(a, b) and np.array_equal(c, b), kw
        assert ma.any()


def test_a_rendered_noise_free_wall_gives_equal_frames(render_seq):
    from handmimic.io.sequence import Sequence

    seq = Sequence.open(render_seq("TI", 1, background="wall"))
    frames = list(seq.frames())
    acted = 0
    for f in frames[:: max(1, len(frames) // 8)]:
        for img in (f.left, f.right):
            for kw in (dict(outline=True, gaps=True, rim_edge=True), dict(outline=True), dict(gaps=True),
                       dict(rim_edge=True, unmix=True)):
                a, b = _numpy(grey_wall.Flattener(**kw), img), grey_wall.Flattener(**kw)(img)
                c = _s17(grey_wall.Flattener(**kw), img)
                assert np.array_equal(a, b) and np.array_equal(c, b), kw
            base = grey_wall.flatten(img)
            acted += int((grey_wall.flatten(img, outline=True, gaps=True, rim_edge=True) != base).sum())
    assert acted > 1000


def test_switch_registered():
    from handmimic.vision import speed18

    assert speed18.SWITCHES["clean_edge_compiled"] is fastedge._ON and fastedge._ON[0]
    assert fastedge.enabled() == fastwall.enabled()


def test_pipeline_records_equal_with_the_switch_off(render_seq, same_records):
    """A noise-free wall sequence through the default pipeline (grey_wall_clean_edge on): the same records
    with the compiled clean-edge steps as with session 17's NumPy ones."""
    from handmimic.eval.movements import run_sequence_dir

    path = render_seq("TI", 1, background="wall")
    new, _ = run_sequence_dir(path, {})
    try:
        fastedge._ON[0] = False
        old, _ = run_sequence_dir(path, {})
    finally:
        fastedge._ON[0] = True
    same_records(new, old)
    assert sum(r["state"] == "tracking" for r in new) > len(new) // 2
