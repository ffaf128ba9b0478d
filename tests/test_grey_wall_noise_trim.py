"""``PipelineConfig.grey_wall_noise_trim`` (vision/grey_wall._noise_trim): on a noisy grey wall the
mask's outline pixels nearer the wall's level than the hand's grey beside them are wall, and specks of
the hand at the wall's level (holes of 3 px or less) fill; without noise the masks are unchanged."""

import numpy as np

from handmimic.vision import grey_wall


def _bar(noise: float, seed: int = 5):
    """A 30 px bar on a 140 wall whose outer 3 px are a dark rim (60) and the rest bright (180), with
    a one-pixel shading line at the wall's level across it; (image, the bar's truth mask)."""
    h, w = 240, 320
    img = np.full((h, w), 140.0, np.float32)
    bar = np.zeros((h, w), bool)
    bar[40:200, 60:90] = True
    img[bar] = 60.0
    img[43:197, 63:87] = 180.0
    img[120, 63:87] = 140.0  # the band where the shading crosses the wall's level
    rng = np.random.default_rng(seed)
    img = np.clip(img + rng.normal(0.0, noise, img.shape), 0, 255).round().astype(np.uint8)
    return img, bar


def test_the_blur_halo_beside_a_dark_rim_is_trimmed_under_noise():
    img, bar = _bar(8.0)
    old = grey_wall.hand_mask(img)
    new = grey_wall.hand_mask(img, noise_trim=True)
    near = np.zeros_like(bar)  # the wall's 3 px around the bar
    near[37:203, 57:93] = True
    near &= ~bar
    assert np.mean(old[near]) > 0.3  # ad8eab6: the halo's wall pixels mostly kept (noise 8 > tol 3)
    assert np.mean(new[near]) < 0.1
    assert np.mean(new[bar]) > 0.98  # the rim itself stays hand
    assert np.mean(new[bar]) >= np.mean(old[bar]) - 0.005


def test_without_noise_the_masks_are_the_same():
    for seed in (1, 2):
        img, _ = _bar(0.0, seed)
        assert np.array_equal(grey_wall.hand_mask(img), grey_wall.hand_mask(img, noise_trim=True))
    img, _ = _bar(0.0)
    img[100, 70] = 140  # a 1 px hole at the wall's level inside the bar: kept without noise, as before
    assert np.array_equal(grey_wall.hand_mask(img), grey_wall.hand_mask(img, noise_trim=True))


def test_the_key_reaches_the_flattener():
    from handmimic.pipeline import PipelineConfig as PC

    assert PC.from_dict({"grey_wall_noise_trim": True}).grey_wall_noise_trim
    f = grey_wall.Flattener(noise_trim=True)
    img, _ = _bar(8.0)
    out = f(np.dstack([img] * 3))
    assert f.acted and out.shape == (240, 320, 3)
    assert np.array_equal(out[..., 0] > 0, grey_wall.hand_mask(img, noise_trim=True) & (img > 0))


def test_an_off_default_open_hand_on_the_wall(render_seq):
    """OH seed 4 on the wall with noise 8, vary-look (bright skin, side light), lens distortion and
    off-centre principal points (/tmp/pool_walloff OH_s4): on ad8eab6 (and with the key off) the
    initialisation never solved (thumb: no 3-D point, every finger joint not solved): the blur's halo
    widened the mask 1-2 px beside every dark rim."""
    from handmimic.eval.movements import evaluate_sequence

    seq = render_seq("OH", 4, background="wall", noise=8.0, distortion=True, principal_offset=True,
                     vary_look=True)
    v = evaluate_sequence(seq, {"grey_wall_noise_trim": True})
    assert v["success"], v["reasons"]
