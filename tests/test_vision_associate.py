"""Data association of paper §3.2: gating on the innovation covariance, one candidate per finger."""

import numpy as np

from handmimic.vision.associate import BIG, assign, gated_costs


def test_gate_uses_the_mahalanobis_distance():
    pred = np.array([[0.0, 0.0]])
    S = np.array([np.diag([4.0, 100.0])])  # std 2 px in u, 10 px in v
    cand = np.array([[7.0, 0.0], [0.0, 20.0], [0.0, 40.0]])
    cost = gated_costs(pred, S, cand, gate_chi2=9.21, gate_max=100.0)
    # 20 px along the uncertain axis is in the gate, 7 px along the certain one is not
    np.testing.assert_allclose(cost[0, 1], 4.0)  # 20^2 / 100
    assert cost[0, 0] == BIG  # 49 / 4 = 12.25 > 9.21
    assert cost[0, 2] == BIG  # 1600 / 100 = 16


def test_gate_max_px_and_extra_costs():
    pred = np.array([[0.0, 0.0]])
    S = np.array([np.eye(2) * 100.0])
    cand = np.array([[3.0, 4.0], [30.0, 0.0]])
    cost = gated_costs(pred, S, cand, gate_chi2=13.8, gate_max=10.0, extra=np.array([[1.5, 0.0]]))
    np.testing.assert_allclose(cost[0, 0], 0.25 + 1.5)
    assert cost[0, 1] == BIG


def test_never_one_candidate_for_two_fingers():
    rng = np.random.default_rng(0)
    for _ in range(300):
        F, C = int(rng.integers(1, 6)), int(rng.integers(0, 6))
        pred = rng.uniform(0, 50, (F, 2))
        S = np.array([np.eye(2) * rng.uniform(4, 60) for _ in range(F)])
        cand = rng.uniform(0, 50, (C, 2))
        if C and F > 1:  # two fingers predicted on the same spot, fighting for one candidate
            pred[1] = pred[0]
            cand[0] = pred[0] + 0.5
        cost = gated_costs(pred, S, cand, 13.8, 40.0)
        a = assign(cost)
        cols = list(a.values())
        assert len(cols) == len(set(cols))
        for f, c in a.items():
            assert cost[f, c] < BIG  # every assignment is gated


def test_assignment_prefers_the_global_optimum():
    # finger 0 alone would take candidate 0, but then finger 1 has nothing: the optimum swaps
    pred = np.array([[0.0, 0.0], [4.0, 0.0]])
    S = np.array([np.eye(2) * 4.0, np.eye(2) * 4.0])
    cand = np.array([[2.5, 0.0], [-2.0, 0.0]])
    a = assign(gated_costs(pred, S, cand, 13.8, 50.0))
    assert a == {0: 1, 1: 0}
