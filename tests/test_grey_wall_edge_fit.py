"""``PipelineConfig.grey_wall_edge_fit`` (vision/wall_edge.py): on a noisy grey wall the edge band's
pixels get the grey the dark panel would show, ``g - (1 - a) W``, the coverage ``a`` from the fitted
table; noise-free and dark frames are unchanged."""

import sys
from pathlib import Path

import numpy as np

from handmimic.vision import grey_wall, wall_edge


def _bar(noise: float, seed: int = 3):
    """A bar on a 140 wall with a dark rim (60) on the left whose two outer columns are partly covered
    (coverage 0.75 and 0.4: 80 and 108 on the wall, 45 and 24 on the dark panel) and a bright inside
    (180). Returns (wall frame, dark-panel frame, coverage); the same noise on both."""
    h, w = 240, 320
    hand = np.zeros((h, w), np.float32)
    cov = np.zeros((h, w), np.float32)
    hand[40:200, 58:92] = 60.0
    hand[43:197, 65:90] = 180.0
    cov[40:200, 60:92] = 1.0
    cov[40:200, 59] = 0.75
    cov[40:200, 58] = 0.4
    rng = np.random.default_rng(seed)
    n = rng.normal(0.0, noise, (h, w)).astype(np.float32)
    wall = np.clip(cov * hand + (1 - cov) * 140.0 + n, 0, 255).round().astype(np.uint8)
    dark = np.clip(cov * hand + n, 0, 255).round().astype(np.uint8)
    dark[cov == 0] = 0
    return wall, dark, cov


def test_the_dark_rims_partly_covered_pixels_move_to_the_dark_panels_grey():
    for seed in (3, 4):
        img, dark, _ = _bar(8.0, seed)
        old = grey_wall.flatten(img, noise_trim=True, ring_grow=True)
        new = grey_wall.flatten(img, noise_trim=True, ring_grow=True, edge_fit=True)
        rows = slice(50, 190)
        cols = slice(56, 62)  # the partly covered columns, the rim's first full ones and the wall beside them
        e_old = np.abs(old[rows, cols].astype(int) - dark[rows, cols]).mean()
        e_new = np.abs(new[rows, cols].astype(int) - dark[rows, cols]).mean()
        assert e_old > 25  # the wall-mixed grey (and the mask's missing pixels)
        assert e_new < 0.6 * e_old
        assert np.array_equal(new[rows, 66:86], old[rows, 66:86])  # the inside (beyond the band) untouched
        assert not new[:, :50].any() and not new[:20].any()  # the wall stays black


def test_without_noise_the_frames_are_the_same():
    img, _, _ = _bar(0.0)
    before = wall_edge.CALLS[0]
    for trim in (False, True):
        assert np.array_equal(grey_wall.flatten(img, noise_trim=trim, ring_grow=True),
                              grey_wall.flatten(img, noise_trim=trim, ring_grow=True, edge_fit=True))
    assert wall_edge.CALLS[0] == before  # it never ran


def test_a_dark_frame_is_never_flattened_so_never_fitted():
    img, dark, _ = _bar(8.0)
    before = wall_edge.CALLS[0]
    f = grey_wall.Flattener(noise_trim=True, ring_grow=True, edge_fit=True)
    out = f(dark)
    assert f.acted is False and out is dark
    assert wall_edge.CALLS[0] == before


def test_the_signed_distance_of_a_straight_edge():
    m = np.zeros((40, 40), bool)
    m[:, 20:] = True
    phi = wall_edge.signed_distance(m)
    assert np.allclose(phi[10:30, 20], 0.5, atol=0.05)  # the mask's first column: half a pixel inside
    assert np.allclose(phi[10:30, 19], -0.5, atol=0.05)
    assert np.allclose(phi[10:30, 21], 1.5, atol=0.08)
    assert np.all(np.diff(phi[20, 16:24]) > 0.9)  # rising across the edge (saturating beyond ~3.7 px)


def test_empty_mask_does_nothing():
    g = np.full((40, 50), 140, np.uint8)
    out = np.zeros_like(g)
    assert wall_edge.edge_fit(out, np.zeros(g.shape, bool), g, g) == 0
    assert not out.any()


def test_the_table_falls_back_to_the_mean_over_the_hands_level():
    S = np.zeros((8, 28, 14))
    N = np.zeros((8, 28, 14))
    S[3, 10, 2], N[3, 10, 2] = 0.9 * 6, 6  # enough samples: its own mean
    S[3, 10, 5], N[3, 10, 5] = 0.3 * 2, 2  # too few: the mean over hin, (5.4 + 0.6) / 8
    t = wall_edge.make_table(S, N)
    assert abs(t[3, 10, 2] - 0.9) < 1e-6
    assert abs(t[3, 10, 5] - 0.75) < 1e-6 and abs(t[3, 10, 0] - 0.75) < 1e-6
    assert np.isnan(t[0, 0, 0])  # nothing known: the rule clip(0.5 + phi) in coverage()
    a, band = wall_edge.coverage(np.ones((20, 20), bool), np.zeros((20, 20), np.float32), tab=t)
    assert np.all((a >= 0) & (a <= 1))


def test_the_stored_table_is_a_coverage():
    t = wall_edge.table()
    assert t.shape == (int(2 * wall_edge.BAND / wall_edge.PHI_BIN), wall_edge.D_N, wall_edge.H_N)
    k = np.isfinite(t)
    assert k.sum() > 1000 and np.all((t[k] >= -0.01) & (t[k] <= 1.01))
    # outside the mask (phi < -1.5) at the wall's own grey: wall; inside (phi > 1.5) at the hand's: hand
    i_wall = int((0 - wall_edge.D_LO) / wall_edge.D_BIN)
    assert np.nanmean(t[0, i_wall]) < 0.2
    i_dark = int((-100 - wall_edge.D_LO) / wall_edge.D_BIN)
    j_dark = int((-100 - wall_edge.H_LO) / wall_edge.H_BIN)
    assert t[-1, i_dark, j_dark] > 0.8


def test_the_fit_recovers_a_known_coverage(tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import fit_wall_edge

    wall, dark, cov = _bar(0.0)
    wall = np.stack([np.stack([wall, wall])])
    dark = np.stack([np.stack([dark, dark])])
    np.savez(tmp_path / "t.npz", wall=wall, dark=dark)
    S, N = fit_wall_edge.accumulate([tmp_path / "t.npz"], reps=1)
    assert N.sum() > 500
    # the wall beside the hand (grey within 8 levels of it, well outside the mask) has no coverage
    i0 = int((0 - wall_edge.D_LO) / wall_edge.D_BIN)
    assert S[0, i0].sum() / max(1, N[0, i0].sum()) < 0.05
    # the dark rim's full pixels (about -80 levels) are covered
    i80 = int((-80 - wall_edge.D_LO) / wall_edge.D_BIN)
    assert S[4:, i80].sum() / max(1, N[4:, i80].sum()) > 0.9


def test_the_key_reaches_the_flattener():
    from handmimic.pipeline import PipelineConfig as PC

    assert not PC().grey_wall_edge_fit
    assert PC.from_dict({"grey_wall_edge_fit": True}).grey_wall_edge_fit
    img, _, _ = _bar(8.0)
    f = grey_wall.Flattener(noise_trim=True, ring_grow=True, edge_fit=True)
    out = f(np.dstack([img] * 3))
    assert f.acted and out.shape == (240, 320, 3)
    assert np.array_equal(out[..., 0], grey_wall.flatten(img, noise_trim=True, ring_grow=True, edge_fit=True))
