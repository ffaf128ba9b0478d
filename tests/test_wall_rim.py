"""``PipelineConfig.grey_wall_rim_edge`` (vision/wall_rim.unmix_edge): the flattened outline's grey with the
hand's grey extrapolated to its silhouette, on a constructed hand whose shading falls toward its edge,
rendered 4x4-supersampled on a grey-140 wall and on the dark panel (the dark render is the truth)."""

import numpy as np

from handmimic.vision import grey_wall

W = 140.0


def _disc(bg: float, cx: float = 160.3, cy: float = 120.6, r: float = 10.0, ss: int = 4):
    """A shaded disc of radius 10 px (grey 40 at its silhouette rising to 220 at its centre: a fingertip seen
    end-on) on a uniform background ``bg``, antialiased by ``ss`` x ``ss`` samples a pixel."""
    h, w = 240, 320
    ys, xs = np.mgrid[0:h * ss, 0:w * ss]
    y = (ys + 0.5) / ss - cy
    x = (xs + 0.5) / ss - cx
    rr = np.sqrt(x * x + y * y) / r
    hand = rr < 1.0
    grey = 40.0 + 180.0 * np.sqrt(np.clip(1.0 - rr, 0.0, 1.0))
    img = np.where(hand, grey, bg).reshape(h, ss, w, ss).mean(axis=(1, 3))
    return np.round(img).astype(np.uint8)


def _dist(cx: float = 160.3, cy: float = 120.6):
    ys, xs = np.mgrid[0:240, 0:320]
    return np.hypot(xs + 0.5 - cx, ys + 0.5 - cy)


def _rim_errors(flat, dark, cx, cy):
    """The mean and mean absolute error of the flattened outline (pixels both hold, beyond 7 px)"""
    outline = (flat > 0) & (dark > 0) & (_dist(cx, cy) > 7.0)
    e = flat.astype(float)[outline] - dark.astype(float)[outline]
    return e.mean(), np.abs(e).mean()


def test_the_outline_unmixed_from_the_edge_is_nearer_the_dark_render():
    for cx, cy in ((160.3, 120.6), (100.1, 80.8), (200.7, 150.2)):  # three sub-pixel phases
        wall, dark = _disc(W, cx, cy), _disc(0.0, cx, cy)
        old = grey_wall.flatten(wall, outline=True, gaps=True, rim=True)
        new = grey_wall.flatten(wall, outline=True, gaps=True, rim_edge=True)
        assert np.array_equal(old > 0, dark > 0) and np.array_equal(new > 0, dark > 0)  # the same, exact, mask
        bias_old, err_old = _rim_errors(old, dark, cx, cy)
        bias_new, err_new = _rim_errors(new, dark, cx, cy)
        # fd5e14f's rim reads the outline too bright (6.6-8.7 levels): the inside is brighter than the edge
        assert bias_old > 5.0
        assert abs(bias_new) < 0.7 * bias_old  # (2.5-4.4)
        assert err_new < 0.85 * err_old  # (|error| 8.0-8.8 -> 5.6-6.4)
        inside = _dist(cx, cy) < 6.0  # only the outline pixels change
        assert np.array_equal(new[inside], wall[inside])


def test_the_key_reaches_the_flattener_and_a_dark_frame_is_untouched():
    from handmimic.pipeline import PipelineConfig as PC

    assert not PC().grey_wall_rim_edge
    assert PC.from_dict({"grey_wall_rim_edge": True}).grey_wall_rim_edge
    f = grey_wall.Flattener(outline=True, gaps=True, rim_edge=True)
    wall = _disc(W)
    out = f(wall)
    assert f.acted and np.array_equal(out, grey_wall.flatten(wall, outline=True, gaps=True, rim_edge=True))
    f = grey_wall.Flattener(outline=True, gaps=True, rim_edge=True)
    dark = _disc(0.0)
    assert f(dark) is dark and not f.acted


def test_clean_edge_takes_the_nearest_frame_on_a_noise_free_view_only():
    from handmimic.pipeline import PipelineConfig as PC
    from handmimic.vision import wall_rim

    assert PC().grey_wall_clean_edge  # on by default (session 17)
    assert not PC.from_dict({"grey_wall_clean_edge": False}).grey_wall_clean_edge
    wall = _disc(W)
    rng = np.random.default_rng(3)
    noisy = np.clip(wall + rng.normal(0.0, 8.0, wall.shape), 0, 255).round().astype(np.uint8)
    assert wall_rim.noise_free(wall) and not wall_rim.noise_free(noisy)
    f = grey_wall.Flattener(noise_trim=True, ring_grow=True, clean_edge=True)
    assert np.array_equal(f(wall), grey_wall.flatten(wall, True, outline=True, gaps=True, ring_grow=True,
                                                     rim_edge=True))
    assert not np.array_equal(f(wall), grey_wall.flatten(wall, True, ring_grow=True))  # it acts there
    f = grey_wall.Flattener(noise_trim=True, ring_grow=True, clean_edge=True)
    assert np.array_equal(f(noisy), grey_wall.flatten(noisy, True, ring_grow=True))  # a noisy view: as before
    assert not (f.outline or f.gaps or f.rim_edge)
