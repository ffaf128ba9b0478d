"""grey_wall_flat (vision/grey_wall.py): a grey frame on a plain non-dark wall becomes the paper's
dark-panel frame (the wall 0, the hand's grey kept); dark and colour frames pass untouched."""

import numpy as np
import pytest

from handmimic.vision import grey_wall


def _scene(wall: float):
    """A shaded bar (a finger: grey 60 at its right rim rising to 190 at its left, so that its shading
    crosses any wall level in 70..180 along a line inside it) and a ring-shaped part around a flat
    hole (a pinch's loop), on a wall of grey ``wall``; the same scene on black."""
    h, w = 240, 320  # (the hand a small part of the frame, as in a real view: the wall model is its wide median)
    dark = np.zeros((h, w), np.float32)
    xs = np.arange(20, 45)
    dark[20:100, 20:45] = np.linspace(190, 60, xs.size)[None, :]  # the bar
    yy, xx = np.mgrid[:h, :w]
    r = np.hypot(yy - 80, xx - 130)
    ring = (r >= 20) & (r <= 32)
    dark[ring] = 180.0 - 3.0 * (r[ring] - 20)  # 180 .. 144: brighter than a 140 wall
    img = dark.copy()
    img[dark == 0] = wall
    return img.round().astype(np.uint8), dark.round().astype(np.uint8), r < 20


@pytest.mark.parametrize("wall", [140.0, 100.0, 220.0])
def test_a_grey_wall_becomes_the_dark_panel(wall):
    img, dark, hole = _scene(wall)
    assert grey_wall.decide(img)
    out = grey_wall.flatten(img)
    hand = dark > 0
    # the hand's grey kept where the dark render has it (the line where the bar's shading crosses the
    # wall's level included: only a pixel of its ends at the outline may go), the wall 0
    assert np.mean(out[hand] == dark[hand]) > 0.99
    assert np.mean(out[~hand] == 0) > 0.99  # (a pixel of blur halo along a high-contrast edge may stay)
    if wall == 140.0:  # the flat hole inside the ring stays wall (against a brighter or darker wall its
        assert np.all(out[hole] == 0)  # blurred rim is wider and the hole fills: grey_wall's docstring)


def test_the_shading_line_at_the_wall_level_is_bridged():
    img, dark, _ = _scene(140.0)
    col = np.argmin(np.abs(dark[50, 20:45].astype(int) - 140)) + 20  # the bar's column at the wall's level
    assert abs(int(img[50, col]) - 140) <= 3
    out = grey_wall.flatten(img)
    assert np.all(out[25:95, col] > 0)  # not a cut through the finger


def test_dark_and_colour_frames_are_left_alone():
    img, dark, _ = _scene(140.0)
    assert not grey_wall.decide(dark)
    colour = np.dstack([img, img, np.clip(img.astype(int) + 30, 0, 255).astype(np.uint8)])
    assert not grey_wall.decide(colour)
    f = grey_wall.Flattener()
    assert f(dark) is dark and f(img) is img  # the first frame decided: dark, so never acts
    g = grey_wall.Flattener()
    assert g(img) is not img and g.acted
    f = grey_wall.Flattener(outline=True, gaps=True)  # (the outline and gap rules: inside flatten only)
    assert f(dark) is dark and f(img) is img


def test_a_thumb_on_the_grey_wall_render(render_seq):
    """The synthetic light wall (grey 140): on 68878b9 the thumb's fold came out 20-47 mm off on every
    seed 0-9 of T (the tracker's grey test left the hand's wall-level shading out)."""
    from handmimic.eval.movements import evaluate_sequence

    seq = render_seq("T", 0, background="wall")
    v = evaluate_sequence(seq, {})
    assert v["success"], v["reasons"]


def test_a_dim_hand_on_a_noisy_wall_keeps_its_outline():
    """A bar only 20 levels above a 140 wall under noise sigma 8 (vary-look's dim skin with
    ``--noise 8``): the halo trim compares single pixels at 2 sigmas of the blurred frame's noise, so the
    bar's outline stays hand (with the unblurred frame's sigma, 16 levels, most of its outer 2 px went)."""
    h, w = 240, 320
    rng = np.random.default_rng(3)
    img = np.full((h, w), 140.0, np.float32)
    img[40:200, 60:90] = 160.0  # the bar, 30 px wide
    img = np.clip(img + rng.normal(0.0, 8.0, img.shape), 0, 255).round().astype(np.uint8)
    m = grey_wall.hand_mask(img)
    bar = np.zeros((h, w), bool)
    bar[40:200, 60:90] = True
    edge = bar.copy()  # the bar's outer 2 px
    edge[42:198, 62:88] = False
    assert np.mean(m[bar]) > 0.97
    assert np.mean(m[edge]) > 0.9
    assert np.mean(m[~bar]) < 0.01


def _wedge_scene():
    """Two shaded fingers (bright inside, rims darker than the 140 wall) joined at a palm, with a
    3-px wedge of wall between them that opens upward; a region of the palm shaded exactly at the
    wall's level (a folded tip's even shading). Returns (wall frame, dark frame, wedge, level patch)."""
    h, w = 240, 320
    dark = np.zeros((h, w), np.float32)
    xs = np.arange(22)
    prof = 90.0 + 90.0 * np.sin(np.pi * (xs + 0.5) / 22)  # rims ~96, inside 180
    dark[30:130, 100:122] = prof[None, :]
    dark[30:130, 125:147] = prof[None, :]
    dark[130:200, 100:147] = 170.0
    dark[150:170, 115:130] = 140.0  # exactly the wall's level, inside the palm
    img = dark.copy()
    img[dark == 0] = 140.0
    wedge = np.zeros((h, w), bool)
    wedge[30:130, 122:125] = True
    patch = np.zeros((h, w), bool)
    patch[150:170, 115:130] = True
    return img.round().astype(np.uint8), dark.round().astype(np.uint8), wedge, patch


def test_gaps_opens_the_wedge_between_two_fingers_and_keeps_a_level_patch():
    """``grey_wall_gaps``: the blurred test joins the fingers' dark rims across a 3-px wedge and the
    wedge is filled as a hole; the gap rule takes out the wall-level region that reaches the outline,
    and keeps the palm's patch at the wall's level (enclosed by the hand)."""
    img, dark, wedge, patch = _wedge_scene()
    base = grey_wall.hand_mask(img)
    assert np.mean(base[wedge]) > 0.5  # (the earlier behaviour: the wedge is mostly filled)
    m = grey_wall.hand_mask(img, gaps=True)
    assert not m[wedge].any()
    assert m[patch].all()
    assert np.array_equal(m & ~wedge, base & ~wedge)  # nothing else changed


def test_outline_grows_onto_a_rim_darker_than_the_wall():
    """``grey_wall_outline``: a bar bright inside (200) whose shading falls to 120 at its rims (darker
    than the 140 wall), with half-covered outline pixels on its left: the blur averages the rim, the
    wall and the bright inside to about the wall's level, so the blurred test loses 2-3 of the bar's
    columns; growing into pixels off the wall's grey restores them, and no wall pixel is taken."""
    h, w = 240, 320
    dark = np.zeros((h, w), np.float32)
    dark[40:200, 60:100] = 200.0
    p = np.array([120, 150, 170, 185, 195], np.float32)
    dark[40:200, 60:65] = p[None, :]
    dark[40:200, 95:100] = p[::-1][None, :]
    img = dark.copy()
    img[dark == 0] = 140.0
    img[40:200, 59] = 0.5 * 120 + 0.5 * 140  # half-covered outline pixels
    dark[40:200, 59] = 0.5 * 120
    img = img.round().astype(np.uint8)
    hand = dark > 0
    base = grey_wall.hand_mask(img)
    assert np.mean(base[hand]) < 0.96  # (the earlier behaviour: columns 59, 60 and 99 lost)
    m = grey_wall.hand_mask(img, outline=True)
    assert np.all(m[hand])
    assert not m[~hand].any()


def test_outline_on_a_noisy_wall_takes_no_noise():
    """Under noise sigma 8 the growth's tolerance is 3 sigmas of the unblurred noise: the dim bar's
    mask stays as it was off the bar (within a few pixels)."""
    h, w = 240, 320
    rng = np.random.default_rng(3)
    img = np.full((h, w), 140.0, np.float32)
    img[40:200, 60:90] = 160.0
    img = np.clip(img + rng.normal(0.0, 8.0, img.shape), 0, 255).round().astype(np.uint8)
    bar = np.zeros((h, w), bool)
    bar[40:200, 60:90] = True
    m0 = grey_wall.hand_mask(img)
    m = grey_wall.hand_mask(img, outline=True, gaps=True)
    assert np.sum(m[~bar]) - np.sum(m0[~bar]) < 0.01 * np.sum(bar)
    assert np.mean(m[bar]) >= np.mean(m0[bar]) - 0.01


def test_the_wall_render_mask_matches_the_dark_render(render_seq):
    """On a noise-free wall render the hand is the same as on the dark render of the same seed (only the
    background differs), so the dark render's hand (> 0) is the truth of the wall mask. ad8eab6 (the
    blurred test, halo trim, bridge, fill) missed 90-330 of each view's hand pixels (a side of every
    finger, where the rim is darker than the wall and the inside brighter) and filled the wedges of wall
    between the fingers' bases (T s0: 74-260 wrong pixels a view); with ``outline`` and ``gaps`` at most
    ~90 in either class."""
    import cv2

    wall = render_seq("T", 0, background="wall")
    dark = render_seq("T", 0)
    worst_base = worst = 0
    bright = {False: 0, True: 0}
    for view in ("left", "right"):
        for f in (0, 30, 45):
            a = cv2.imread(str(wall / view / f"{f:06d}.png"), cv2.IMREAD_GRAYSCALE)
            b = cv2.imread(str(dark / view / f"{f:06d}.png"), cv2.IMREAD_GRAYSCALE)
            hand = b > 0
            base = grey_wall.hand_mask(a)
            m = grey_wall.hand_mask(a, outline=True, gaps=True)
            worst_base = max(worst_base, int(np.sum(base & ~hand)), int(np.sum(~base & hand)))
            worst = max(worst, int(np.sum(m & ~hand)), int(np.sum(~m & hand)))
            # the outline's grey (rim): pixels whose grey is on the other side of 40 from the dark render's
            for rim in (False, True):
                v = grey_wall.flatten(a, outline=True, gaps=True, rim=rim)
                bright[rim] += int(np.sum((v > 40) != (b > 40)))
    assert worst_base > 200  # (ad8eab6's mask)
    assert worst <= 100, worst
    assert bright[True] < 0.8 * bright[False], bright  # (T s0, six view frames: 4558 -> 3011)


def test_rim_gives_an_outline_pixel_the_dark_panels_grey():
    """``grey_wall_rim``: a bright bar (200) with half-covered outline pixels (0.5 x 200 + 0.5 x 140 on
    the wall, 100 on the dark panel): kept as they are they are 70 levels too bright; unmixed with the
    inside's grey they are the dark panel's; the inside is untouched."""
    h, w = 240, 320
    dark = np.zeros((h, w), np.float32)
    dark[40:200, 60:100] = 200.0
    img = dark.copy()
    img[dark == 0] = 140.0
    img[40:200, 59] = 170.0
    dark[40:200, 59] = 100.0
    img, dark = img.astype(np.uint8), dark.astype(np.uint8)
    keep = grey_wall.flatten(img)
    out = grey_wall.flatten(img, outline=True, gaps=True, rim=True)
    col = out[60:180, 59].astype(int)
    assert np.all(np.abs(keep[60:180, 59].astype(int) - 100) >= 60)
    assert np.all(np.abs(col - 100) <= 2)
    assert np.array_equal(out[45:195, 62:97], dark[45:195, 62:97])


def test_mask_box_is_nonzeros_bounds_grown_and_clipped():
    """segment.mask_box: the set pixels' bounds grown by pad and clipped (ends exclusive), None when empty."""
    from handmimic.vision.segment import mask_box

    m = np.zeros((40, 60), bool)
    assert mask_box(m, 3) is None
    m[5, 7] = m[20, 50] = m[12, 30] = True
    ys, xs = np.nonzero(m)
    assert mask_box(m, 3) == (ys.min() - 3, ys.max() + 4, xs.min() - 3, xs.max() + 4)
    assert mask_box(m, 9) == (0, 30, 0, 60)  # clipped to the frame
