"""``PipelineConfig.grey_wall_unmix`` (vision/wall_unmix.py): on a noisy grey wall the mask's outer
pixel layers get the grey the dark panel would show (the wall's share taken out), where grey_wall's
flattened frame kept the wall-mixed grey; noise-free frames are unchanged."""

import numpy as np

from handmimic.vision import grey_wall, wall_unmix


def _bar(noise: float, seed: int = 3):
    """A bar on a 140 wall with a dark rim (60) whose two outer columns are partly covered (coverage
    0.75 and 0.4: 80 and 108 on the wall, 45 and 24 on the dark panel), the inside bright (180) and a
    lit edge at 150 on the right. (wall frame, dark-panel frame: the same noise on the hand)."""
    h, w = 240, 320
    hand = np.zeros((h, w), np.float32)
    cov = np.zeros((h, w), np.float32)
    hand[40:200, 60:92] = 60.0
    hand[43:197, 65:90] = 180.0
    hand[40:200, 90:92] = 150.0
    cov[40:200, 60:92] = 1.0
    cov[40:200, 59] = 0.75
    cov[40:200, 58] = 0.4
    hand[40:200, 58:60] = 60.0
    rng = np.random.default_rng(seed)
    n = rng.normal(0.0, noise, (h, w)).astype(np.float32)
    wall = np.clip(cov * hand + (1 - cov) * 140.0 + n, 0, 255).round().astype(np.uint8)
    dark = np.clip(cov * hand + n, 0, 255).round().astype(np.uint8)
    dark[cov == 0] = 0
    return wall, dark


def test_the_dark_rims_partly_covered_pixels_get_the_dark_panels_grey():
    for seed in (3, 4):
        img, dark = _bar(8.0, seed)
        old = grey_wall.flatten(img, noise_trim=True, ring_grow=True)
        new = grey_wall.flatten(img, noise_trim=True, ring_grow=True, unmix=True)
        rows = slice(50, 190)
        for col, a in ((58, 0.4), (59, 0.75)):
            keep = old[rows, col] > 0
            assert keep.mean() > 0.5  # (ring_grow keeps most of them)
            e_old = np.abs(old[rows, col].astype(int) - dark[rows, col])[keep].mean()
            e_new = np.abs(new[rows, col].astype(int) - dark[rows, col])[keep].mean()
            assert e_old > 0.8 * (1 - a) * 140  # fd5e14f: the wall-mixed grey, (1 - a) x 140 too bright
            assert e_new < 0.5 * e_old and e_new < 20
        assert np.array_equal(new[rows, 63:89], old[rows, 63:89])  # the inside untouched
        # the lit edge (150, at the wall's level within 1.3 sigmas): left as it was or nearly
        lit = (old[rows, 90:92] > 0) & (new[rows, 90:92] > 0)
        assert np.abs(new[rows, 90:92].astype(int) - old[rows, 90:92])[lit].mean() < 25


def test_without_noise_the_frames_are_the_same():
    img, _ = _bar(0.0)
    for trim in (False, True):
        assert np.array_equal(grey_wall.flatten(img, noise_trim=trim, ring_grow=True),
                              grey_wall.flatten(img, noise_trim=trim, ring_grow=True, unmix=True))


def test_unmix_on_an_empty_mask_does_nothing():
    g = np.full((40, 50), 140, np.uint8)
    out = np.zeros_like(g)
    wall_unmix.unmix(out, np.zeros(g.shape, bool), g, g)
    assert not out.any()


def test_the_key_reaches_the_flattener():
    from handmimic.pipeline import PipelineConfig as PC

    assert not PC().grey_wall_unmix
    assert PC.from_dict({"grey_wall_unmix": True}).grey_wall_unmix
    img, _ = _bar(8.0)
    f = grey_wall.Flattener(noise_trim=True, ring_grow=True, unmix=True)
    out = f(np.dstack([img] * 3))
    assert f.acted and out.shape == (240, 320, 3)
    assert np.array_equal(out[..., 0], grey_wall.flatten(img, noise_trim=True, ring_grow=True, unmix=True))
