"""``PipelineConfig.grey_wall_ring_grow`` (vision/grey_wall._ring_grow): on a noisy grey wall the mask
grows into its ring where the ring's grey, averaged along the outline, continues the hand's departure
from the wall (a dark rim's partly covered pixels, a lit edge shaded toward the wall's level), and not
into the wall; without noise the masks are unchanged."""

import numpy as np

from handmimic.vision import grey_wall


def _bar(noise: float, seed: int = 5):
    """A 30 px bar on a 140 wall: its left column a dark rim partly covered (128: 12 below the wall,
    1.5 noise sigmas), then a dark rim (60), the inside bright (180), and on the right a lit edge
    shaded toward the wall's level (150, then 146: 1-1.5 noise sigmas above it).
    (image, the dark rim's faint column, the wall's pixels 2-3 px beyond it)."""
    h, w = 240, 320
    img = np.full((h, w), 140.0, np.float32)
    img[40:200, 61:88] = 60.0
    img[43:197, 64:86] = 180.0
    img[40:200, 60] = 128.0
    img[40:200, 86] = 150.0
    img[40:200, 87] = 146.0
    faint = np.zeros((h, w), bool)
    faint[45:195, 60] = True
    wall = np.zeros((h, w), bool)
    wall[45:195, 57:59] = True
    rng = np.random.default_rng(seed)
    img = np.clip(img + rng.normal(0.0, noise, img.shape), 0, 255).round().astype(np.uint8)
    return img, faint, wall


def test_the_faint_outline_is_grown_into_and_the_wall_is_not():
    for seed in (5, 6):
        img, faint, wall = _bar(8.0, seed)
        old = grey_wall.hand_mask(img, noise_trim=True)
        new = grey_wall.hand_mask(img, noise_trim=True, ring_grow=True)
        assert np.mean(old[faint]) < 0.5  # 81c1203 (noise_trim): its single-pixel test takes them for halo
        assert np.mean(new[faint]) > 0.85
        assert np.mean(new[wall]) < 0.1  # the wall 2-3 px beyond stays out (the next column: 0.2-0.4 leak)
        assert np.mean(new[45:195, 59]) < 0.5
        assert np.all(new >= old)  # only grows
        assert np.mean(new[45:195, 86:88]) >= np.mean(old[45:195, 86:88])  # the lit edge (kept by the blur)


def test_without_noise_the_masks_are_the_same():
    for seed in (1, 2):
        img, _, _ = _bar(0.0, seed)
        for trim in (False, True):
            assert np.array_equal(grey_wall.hand_mask(img, noise_trim=trim),
                                  grey_wall.hand_mask(img, noise_trim=trim, ring_grow=True))


def test_the_key_reaches_the_flattener():
    from handmimic.pipeline import PipelineConfig as PC

    assert PC.from_dict({"grey_wall_ring_grow": True}).grey_wall_ring_grow
    assert PC().grey_wall_ring_grow and PC().grey_wall_noise_trim  # on since session 16
    assert not PC.from_dict({"grey_wall_ring_grow": False}).grey_wall_ring_grow
    f = grey_wall.Flattener(noise_trim=True, ring_grow=True)
    img, _, _ = _bar(8.0)
    out = f(np.dstack([img] * 3))
    assert f.acted and out.shape == (240, 320, 3)
    assert np.array_equal(out[..., 0] > 0, grey_wall.hand_mask(img, noise_trim=True, ring_grow=True) & (img > 0))


def test_an_off_default_index_on_the_noisy_wall(render_seq):
    """I seed 3 on the wall with noise 8, vary-look (side light from +x), lens distortion and off-centre
    principal points (/tmp/pool_walloff I_s3): fails on 81c1203 (its defaults) and with
    grey_wall_noise_trim alone; passes with ring_grow as well."""
    from handmimic.eval.movements import evaluate_sequence

    seq = render_seq("I", 3, background="wall", noise=8.0, distortion=True, principal_offset=True,
                     vary_look=True)
    v = evaluate_sequence(seq, {"grey_wall_noise_trim": True, "grey_wall_ring_grow": True})
    assert v["success"], v["reasons"]
