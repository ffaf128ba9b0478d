"""Data association of fingertip candidates with the Kalman predictions (paper §3.2, fig. 3e).

Each finger's candidate must fall inside its gate: the squared Mahalanobis
distance of the innovation, y^T S^-1 y with S = H P H^T + R, below
``gate_chi2`` (and within ``gate_max`` px). Among the gated pairs the
assignment minimising the summed cost is taken (Hungarian method,
scipy.optimize.linear_sum_assignment), so one candidate never goes to two
fingers; a finger without a gated candidate gets none and its filter coasts.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

BIG = 1e6


def gated_costs(pred: np.ndarray, S: np.ndarray, cand: np.ndarray, gate_chi2: float,
                gate_max: float, extra: np.ndarray | None = None) -> np.ndarray:
    """Cost matrix (F, C): Mahalanobis d^2 (+ ``extra``) where gated, ``BIG`` elsewhere.

    pred: (F, 2) predicted points px; S: (F, 2, 2) innovation covariances px^2;
    cand: (C, 2) candidate points px; extra: (F, C) non-negative additions."""
    F, C = len(pred), len(cand)
    cost = np.full((F, C), BIG)
    if F == 0 or C == 0:
        return cost
    y = cand[None, :, :] - pred[:, None, :]  # (F, C, 2)
    Sinv = np.linalg.inv(S)  # (F, 2, 2)
    d2 = np.einsum("fci,fij,fcj->fc", y, Sinv, y)
    ok = (d2 < gate_chi2) & (np.linalg.norm(y, axis=2) < gate_max)
    c = d2 + (extra if extra is not None else 0.0)
    cost[ok] = c[ok]
    return cost


def assign(cost: np.ndarray) -> dict[int, int]:
    """Finger row -> candidate column for the optimal one-to-one assignment among gated pairs."""
    if cost.size == 0:
        return {}
    rows, cols = linear_sum_assignment(cost)
    return {int(r): int(c) for r, c in zip(rows, cols) if cost[r, c] < BIG}
