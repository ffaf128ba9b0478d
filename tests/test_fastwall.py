"""vision/fastwall.py: grey_wall's mask with its per-pixel steps compiled gives the same masks and
flattened frames as grey_wall's NumPy code (switched by ``fastwall._ON``), on constructed scenes
(shading ramps at the wall's level, holes, specks, noise, a hand touching the frame's border) and on
a rendered wall sequence, with every key combination."""

import itertools

import cv2
import numpy as np
import pytest

from handmimic._numba import HAVE_NUMBA
from handmimic.vision import fastwall, grey_wall

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba")

KEYS = list(itertools.product([False, True], repeat=4))  # noise_trim, outline, gaps, rim


def _both(img, keys):
    try:
        fastwall._ON[0] = False
        a, ma = grey_wall.flatten(img, *keys), grey_wall.hand_mask(img, *keys[:3])
        fastwall._ON[0] = True
        b, mb = grey_wall.flatten(img, *keys), grey_wall.hand_mask(img, *keys[:3])
    finally:
        fastwall._ON[0] = True
    return a, b, ma, mb


def _scene(rng, noise, border):
    h, w = 240, 320
    img = np.full((h, w), 140.0)
    yy, xx = np.mgrid[:h, :w]
    for _ in range(4):  # bars with a shading ramp through the wall's level (the bridge's lines)
        y0, x0 = rng.integers(0, h - 60), rng.integers(0, w - 30)
        bw = rng.integers(8, 25)
        img[y0:y0 + 60, x0:x0 + bw] = np.linspace(rng.uniform(150, 220), rng.uniform(40, 130), bw)[None, :]
    for _ in range(3):  # rings around holes, flat or shaded
        cy, cx, r0 = rng.integers(30, h - 30), rng.integers(30, w - 30), rng.uniform(4, 14)
        r = np.hypot(yy - cy, xx - cx)
        ring = (r >= r0) & (r <= r0 + 8)
        img[ring] = 180.0 - 4.0 * (r[ring] - r0)
        if rng.random() < 0.5:
            img[r < r0] = 140.0 + rng.uniform(-6, 6, (r < r0).sum())
    for _ in range(20):  # specks
        y, x = rng.integers(0, h - 4), rng.integers(0, w - 4)
        img[y:y + rng.integers(1, 6), x:x + rng.integers(1, 6)] = rng.uniform(60, 220)
    if border:  # the hand through the frame's edge
        img[:, :30] = np.linspace(200, 120, 30)[None, :]
        img[h - 20:, 100:160] = 60.0
    img = img + rng.normal(0, noise, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("seed", range(6))
def test_constructed_scenes_give_equal_masks(seed):
    rng = np.random.default_rng(seed)
    img = _scene(rng, noise=[0.0, 2.0, 8.0][seed % 3], border=seed >= 3)
    for keys in KEYS:
        a, b, ma, mb = _both(img, keys)
        assert np.array_equal(ma, mb), keys
        assert np.array_equal(a, b), keys
        assert ma.any()


def test_an_empty_wall_and_a_threshold_at_an_integer():
    flat = np.full((120, 160), 140, np.uint8)
    for keys in KEYS:
        a, b, ma, mb = _both(flat, keys)
        assert not mb.any() and np.array_equal(a, b) and not b.any()
    # the blurred test in float32 as NumPy 2 compares a float32 array with a Python float
    gb = np.array([[143]], np.uint8)
    m = np.array([[140]], np.uint8)
    assert fastwall._fg_bbox(gb, m, np.float32(2.99999999))[0][0, 0] == 0  # float32(2.99999999) == 3
    assert (np.abs(np.float32(3.0) * np.ones(1, np.float32)) > 2.99999999)[0] == np.False_


def test_three_channel_frames():
    img = _scene(np.random.default_rng(7), noise=0.0, border=False)
    bgr = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    try:
        fastwall._ON[0] = False
        a = grey_wall.flatten(bgr)
        fastwall._ON[0] = True
        b = grey_wall.flatten(bgr)
    finally:
        fastwall._ON[0] = True
    assert a.ndim == 3 and np.array_equal(a, b)


@pytest.mark.parametrize("ab", [(1, 1), (1, 2), (2, 1), (1, 3), (3, 1), (2, 2)])
def test_the_bridge_ramp_arithmetic_is_numpys_float32(ab):
    """One off-mask pixel ``a`` steps from a mask pixel and ``b`` from another along a row, on rows 5
    apart (no other pair reaches it): bridged exactly where NumPy's float32 test says."""
    a, b = ab
    rng = np.random.default_rng(a * 10 + b)
    n = 4000
    ga, gbv, v = rng.integers(0, 256, n), rng.integers(0, 256, n), rng.integers(0, 256, n)
    lin = (ga.astype(np.float32) * b + gbv.astype(np.float32) * a) / (a + b)
    v[: n // 2] = np.round(lin[: n // 2] + rng.choice([-3, -2, 2, 3], n // 2)).clip(0, 255)  # near the tolerance
    tol = 2.9999999  # (a float32 3.0)
    want = ((ga - 140) * (gbv - 140) < 0) & (np.abs(v.astype(np.float32) - lin) <= tol)
    g = np.zeros((5 * n, a + b + 1), np.uint8)
    fg = np.zeros_like(g)
    g[::5, 0], g[::5, -1], g[::5, 1:-1] = ga, gbv, v[:, None]
    fg[::5, 0] = fg[::5, -1] = 1
    m = np.full_like(g, 140)
    out, bg = fastwall._bridge_k(fg, cv2.dilate(fg, np.ones((7, 7), np.uint8)), g, m, np.float32(tol), 3)
    assert np.array_equal(out[::5, a].astype(bool), want)
    assert want.sum() > 100 and np.array_equal(bg, 1 - out)
    ref = grey_wall._bridge(fg, g.astype(np.float32), m.astype(np.float32), tol)  # NumPy's own code
    assert np.array_equal(ref[::5, a].astype(bool), want)


def test_a_rendered_wall_sequence_gives_equal_frames(render_seq):
    from handmimic.io.sequence import Sequence

    seq = Sequence.open(render_seq("T", 0, background="wall"))
    frames = list(seq.frames())
    for f in frames[:: max(1, len(frames) // 6)]:
        for img in (f.left, f.right):
            for keys in [(False,) * 4, (True, True, True, True), (True, False, False, False)]:
                a, b, ma, mb = _both(img, keys)
                assert np.array_equal(ma, mb) and np.array_equal(a, b)


def test_wall_model_u8_is_wall_models_grey():
    from handmimic.vision.segment import wall_model

    img = _scene(np.random.default_rng(3), 2.0, True)
    assert np.array_equal(fastwall.wall_model_u8(img).astype(np.float32), wall_model(img))


def test_robust_std_int_is_segments_robust_std():
    from handmimic.vision.segment import _robust_std

    rng = np.random.default_rng(11)
    for t in range(600):
        sh = (int(rng.integers(1, 40)), int(rng.integers(1, 40)))
        if t % 3 == 0:
            d = rng.integers(-255, 256, sh)
        else:
            d = np.round(rng.normal(rng.uniform(-20, 20), rng.uniform(0.1, 30), sh)).clip(-255, 255).astype(int)
        assert fastwall.robust_std_int(d) == _robust_std(d.astype(np.float32))


def test_specks_runs_is_cv2s_components():
    rng = np.random.default_rng(5)
    for _ in range(300):
        h, w = int(rng.integers(1, 60)), int(rng.integers(1, 60))
        a = (rng.random((h, w)) < rng.uniform(0.05, 0.7)).astype(np.uint8)
        ma = int(rng.integers(1, 40))
        got = a.copy()
        fastwall._specks_runs(got, ma)
        n, lab, st, _ = cv2.connectedComponentsWithStats(a, connectivity=8)
        want = a.copy()
        want[np.isin(lab, [i for i in range(1, n) if st[i, cv2.CC_STAT_AREA] < ma])] = 0
        assert np.array_equal(got, want)


@pytest.mark.parametrize("seed", range(4))
def test_ring_grow_on_the_compiled_mask_equals_numpy(seed):
    """``ring_grow`` in the compiled path (``fastwall.hand_mask_box``): the same masks and flattened
    frames as the NumPy path, with every other mask key, on noisy scenes (where it grows) and a
    noise-free one."""
    rng = np.random.default_rng(100 + seed)
    img = _scene(rng, noise=[8.0, 4.0, 8.0, 0.0][seed], border=seed % 2 == 1)
    grown = 0
    for trim, outline, gaps in itertools.product([False, True], repeat=3):
        kw = dict(noise_trim=trim, outline=outline, gaps=gaps, ring_grow=True)
        try:
            fastwall._ON[0] = False
            a, ma = grey_wall.flatten(img, **kw), grey_wall.hand_mask(img, **kw)
            base = grey_wall.hand_mask(img, noise_trim=trim, outline=outline, gaps=gaps)
            fastwall._ON[0] = True
            b, mb = grey_wall.flatten(img, **kw), grey_wall.hand_mask(img, **kw)
        finally:
            fastwall._ON[0] = True
        assert np.array_equal(ma, mb) and np.array_equal(a, b)
        if not (outline or gaps):
            grown += int((ma & ~base).sum())
    if seed == 3:
        assert grown == 0  # noise-free: the masks stay as they were
    else:
        assert grown > 0  # the step acted, so the comparison meant something
