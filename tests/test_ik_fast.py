"""hand/fastik.py's compiled kernels against thumb_hidden's NumPy paths on random scenes: equal to
tolerances (different code paths: never bit for bit)."""

import numpy as np
import pytest

from handmimic.hand import fastik
from handmimic.hand import thumb_hidden as th
from handmimic.hand.model import HandModel, HandParams
from test_thumb_hidden_fast import CAMS, HI, LO, _scene  # the same scenes as the NumPy paths' tests


@pytest.fixture
def both_paths():
    yield
    fastik.use(True)


def _views(rng, occ, covered):
    target = occ[0][0][2] + rng.normal(0, 5, 3)  # rays near the folded ring's PIP
    views = []
    for c, cov in zip(CAMS.values(), covered):
        o = c + rng.normal(0, 1, 3)
        d = target - o
        views.append((c, o, d / np.linalg.norm(d), cov))
    return views


@pytest.mark.skipif(not fastik.HAVE_NUMBA, reason="numba missing")
@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("covered", [(True, True), (True, False), (False, True), (False, False)])
@pytest.mark.parametrize("both", [False, True])
def test_thumb_costs_match_numpy(side, covered, both, folded_ring_scene):
    rng = np.random.default_rng(hash((side, covered, both)) % 2 ** 32)
    m, pose, J, occ = _scene(folded_ring_scene, rng, side, both)
    views = _views(rng, occ, covered)
    r_tip = float(m.params.fingers["thumb"].radii[2])
    Q = LO + rng.uniform(0, 1, (700, 4)) * (HI - LO)
    loc = th._thumb_local(m, Q)
    for q_prev in (None, list(LO + rng.uniform(0, 1, 4) * (HI - LO))):
        ref, tips_ref = th._costs(Q, m, pose, views, occ, q_prev, r_tip)
        fast, tips = fastik.thumb_costs(loc, m, pose, views, th._occ_samples(occ), Q, q_prev, r_tip,
                                        th._SAMPLES, th._SIGMA, th._CAP, th._PRIOR)
        np.testing.assert_allclose(tips, tips_ref, atol=1e-9)
        np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-8)
        assert np.ptp(ref) > 1.0  # the costs differ (the test compares something)
        # hidden tips (margin 0) and capped misses both occur in some scenes: the clips are exercised
        assert np.isfinite(fast).all()


@pytest.mark.skipif(not fastik.HAVE_NUMBA, reason="numba missing")
@pytest.mark.parametrize("side", ["right", "left"])
def test_thumb_local_grid_matches_numpy(side):
    m = HandModel(HandParams(side=side))
    rng = np.random.default_rng(5)
    axes = [np.sort(LO[i] + rng.uniform(0, 1, 3 + i) * (HI[i] - LO[i])) for i in range(4)]
    fp = m.params.fingers["thumb"]
    np.testing.assert_allclose(fastik.thumb_local_grid(axes, fp.lengths, fp.twist_deg),
                               th._thumb_local_grid(m, axes), atol=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_refine_same_with_and_without_the_kernels(seed, both_paths, folded_ring_scene):
    rng = np.random.default_rng(seed)
    m, pose, J, occ = _scene(folded_ring_scene, rng)
    ring = occ[0][0]
    rays = {v: (c, ring[1] + rng.normal(0, 2, 3) - c) for v, c in CAMS.items()}
    q_prev = [57.0, 2.0, 48.0, 42.0] if seed else None
    out = []
    for on in (False, True):
        fastik.use(on)
        assert fastik.enabled() == (on and fastik.HAVE_NUMBA)
        out.append(th.refine(m, pose, J, rays, CAMS, q_prev))
    a, b = out
    assert a is not None and b is not None and a[2] == b[2]
    np.testing.assert_allclose([b[0][n] for n in th._THUMB], [a[0][n] for n in th._THUMB], atol=1e-7)
    np.testing.assert_allclose(b[1], a[1], atol=1e-7)


def test_clipped_axes_are_numpy_unique():
    rng = np.random.default_rng(3)
    for _ in range(20):
        qm = LO + rng.uniform(-0.2, 1.2, 4) * (HI - LO)
        axes, counts = th._clipped_axes(qm - th._FINE_HALF, qm + th._FINE_HALF, th._FINE, LO, HI)
        for x, y, l, h, u, c in zip(qm - th._FINE_HALF, qm + th._FINE_HALF, LO, HI, axes, counts):
            ru, rc = np.unique(np.clip(np.linspace(x, y, max(2, int(round((y - x) / th._FINE)) + 1)), l, h),
                               return_counts=True)
            np.testing.assert_array_equal(u, ru)  # the same clip of the same linspace: exact
            np.testing.assert_array_equal(c, rc)
