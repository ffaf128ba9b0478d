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
