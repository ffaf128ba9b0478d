"""hand/thumb_hidden.py's fast cost path (``_costs_fast`` and its helpers) against the reference
``_costs`` / ``_uncovered`` / ``_grid`` on random scenes: equal to tolerances (not bit for bit)."""

import numpy as np
import pytest

from handmimic.hand import thumb_hidden as th
from handmimic.hand.model import LIMITS, HandModel, HandParams, HandPose

CAMS = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}
LO = np.array([LIMITS[n][0] for n in th._THUMB])
HI = np.array([LIMITS[n][1] for n in th._THUMB])


def _scene(make, rng, side="right", both=False):
    m, pose, J = make(rng, side)  # (conftest's folded_ring_scene)
    occ = th.occluders(m, pose, J)
    if both:  # two occluders (the middle folded too), as _OCC with more fingers would give
        J.update(middle_mcp_fe=70.0, middle_pip_fe=90.0)
        occ = occ + [(m.chain("middle", J, pose), np.asarray(m.params.fingers["middle"].radii, float))]
    return m, pose, J, occ


def _views(rng, m, pose, occ, covered):
    r_tip = float(m.params.fingers["thumb"].radii[2])
    target = occ[0][0][2] + rng.normal(0, 5, 3)  # rays near the folded ring's PIP
    views = []
    for (v, c), cov in zip(CAMS.items(), covered):
        o = c + rng.normal(0, 1, 3)
        d = target - o
        views.append((c, o, d / np.linalg.norm(d), cov))
    return views, r_tip


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("covered", [(True, True), (True, False), (False, True)])
@pytest.mark.parametrize("both", [False, True])
def test_costs_fast_matches_reference(side, covered, both, folded_ring_scene):
    rng = np.random.default_rng(hash((side, covered, both)) % 2 ** 32)
    m, pose, J, occ = _scene(folded_ring_scene, rng, side, both)
    views, r_tip = _views(rng, m, pose, occ, covered)
    Q = LO + rng.uniform(0, 1, (500, 4)) * (HI - LO)
    for q_prev in (None, list(LO + rng.uniform(0, 1, 4) * (HI - LO))):
        ref, tips_ref = th._costs(Q, m, pose, views, occ, q_prev, r_tip)
        fast, tips = th._costs_fast(th._thumb_local(m, Q), m, pose, views, th._occ_samples(occ), Q, q_prev, r_tip)
        np.testing.assert_allclose(tips, tips_ref, atol=1e-9)
        np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-8)
        assert np.ptp(ref) > 1.0  # the costs differ (the test compares something)


def test_uncovered_fast_matches_reference_hidden_tips_included(folded_ring_scene):
    rng = np.random.default_rng(7)
    m, pose, J, occ = _scene(folded_ring_scene, rng)
    S, rad = th._occ_samples(occ)
    r_tip = float(m.params.fingers["thumb"].radii[2])
    ring = occ[0][0]
    # tips behind the ring's samples (hidden) and around it (not)
    tips = np.concatenate([ring[1:] * 1.08, ring[2] + rng.normal(0, 15, (300, 3))])
    for cam in CAMS.values():
        ref, fast = th._uncovered(tips, cam, occ), th._uncovered_fast(tips.T, cam, S, rad)
        assert (ref <= 0).any() and (ref > 0).any()
        np.testing.assert_allclose(fast, ref, atol=1e-4)  # ~1e-5 only where a sample is on the sight line
        # what the cost uses: the tip's margin, clipped at 0
        np.testing.assert_allclose(np.maximum(fast + 0.5 * r_tip, 0), np.maximum(ref + 0.5 * r_tip, 0), atol=1e-9)


def test_clipped_grid_is_the_clipped_grid_counted():
    rng = np.random.default_rng(2)
    for _ in range(10):
        qm = LO + rng.uniform(-0.1, 1.1, 4) * (HI - LO)  # near and beyond the faces too
        ref = np.clip(th._grid(qm - th._FINE_HALF, qm + th._FINE_HALF, th._FINE), LO, HI)
        Q, cnt = th._clipped_grid(qm - th._FINE_HALF, qm + th._FINE_HALF, th._FINE, LO, HI)
        assert cnt.sum() == len(ref)
        u, c = np.unique(ref, axis=0, return_counts=True)
        order = np.lexsort(Q.T[::-1])
        np.testing.assert_array_equal(Q[order], u)
        np.testing.assert_array_equal(cnt[order], c)


def _refine_reference(m, pose, views, occ, q_prev, r_tip):
    """refine's two grids through the reference _costs (as the module did before the fast path)."""
    Q = th._grid(LO, HI, th._COARSE)
    cost, _ = th._costs(Q, m, pose, views, occ, q_prev, r_tip)
    qm = th._post_mean(Q, cost)
    Q = np.clip(th._grid(qm - th._FINE_HALF, qm + th._FINE_HALF, th._FINE), LO, HI)
    cost, tips = th._costs(Q, m, pose, views, occ, q_prev, r_tip)
    w = th._weights(cost)
    return w @ Q, w @ tips


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_refine_matches_reference_grids(seed, folded_ring_scene):
    rng = np.random.default_rng(seed)
    m, pose, J, occ = _scene(folded_ring_scene, rng)
    ring = occ[0][0]
    # rays through the ring's PIP (on the folded finger: covered in both views)
    rays = {v: (c, ring[1] - c) for v, c in CAMS.items()}
    q_prev = [57.0, 2.0, 48.0, 42.0] if seed else None
    out = th.refine(m, pose, J, rays, CAMS, q_prev)
    assert out is not None and set(out[2]) == {"left", "right"}
    views = [(c, c, (ring[1] - c) / np.linalg.norm(ring[1] - c), True) for c in CAMS.values()]
    q_ref, tip_ref = _refine_reference(m, pose, views, occ, q_prev, float(m.params.fingers["thumb"].radii[2]))
    np.testing.assert_allclose([out[0][n] for n in th._THUMB], q_ref, atol=1e-7)
    np.testing.assert_allclose(out[1], tip_ref, atol=1e-7)


def test_coarse_cache_follows_the_thumb_geometry():
    a, b = HandModel(), HandModel(HandParams(side="right"))
    b.params.fingers["thumb"].lengths = [v * 1.1 for v in b.params.fingers["thumb"].lengths]
    pose = HandPose.facing_camera(350.0)
    for m in (a, b, a):
        Q, loc = th._coarse_local(m, LO, HI)
        np.testing.assert_allclose(th.thumb_chains(m, pose, Q),
                                   ((loc.reshape(-1, 3) @ m.root_frame("thumb")[1].T + m.root_frame("thumb")[0])
                                    @ pose.R.T + pose.t).reshape(-1, 4, 3), atol=1e-9)
        np.testing.assert_allclose(loc, th._thumb_local(m, th._grid(LO, HI, th._COARSE)), atol=1e-12)


@pytest.mark.parametrize("side", ["right", "left"])
def test_thumb_local_grid_matches_per_posture(side):
    m = HandModel(HandParams(side=side))
    rng = np.random.default_rng(5)
    axes = [np.sort(LO[i] + rng.uniform(0, 1, 3 + i) * (HI[i] - LO[i])) for i in range(4)]
    Q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)
    np.testing.assert_allclose(th._thumb_local_grid(m, axes), th._thumb_local(m, Q), atol=1e-10)
