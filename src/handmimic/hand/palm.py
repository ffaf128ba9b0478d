"""The palm's orientation per frame, from the fingers that are still open.

§4.1 assumes the hand's orientation does not change after calibration, so the
finger-root frames of eq. 8 are fixed. A real hand drifts and rolls a little,
and a few degrees of roll move a finger root ~90 mm from the wrist by several
mm, which the planar IK reads as flexion (an open finger solved with PIP 15 deg).
While at least two of index, middle and ring are open (their tip as far from
the wrist as in the initial pose), their wrist-to-tip directions fix the palm's
rotation: it is the rotation that best maps the calibrated open-hand vectors
onto the observed ones (Kabsch, SVD). With fewer open fingers the last
estimate is kept. ``PipelineConfig.palm_tracking = False`` gives the paper's
fixed orientation.
"""

from __future__ import annotations

import numpy as np

from handmimic.hand.model import HandPose, zero_joints

_OPEN = ("index", "middle", "ring")


class PalmTracker:
    """Per-frame palm pose (palm -> left camera, mm) for :meth:`HandSolver.solve`'s ``palm``.

    open_tol : a finger counts as open when its wrist-to-tip distance is within
        this fraction of the calibrated one.
    max_turn_deg : a rotation from the calibrated orientation larger than this is
        not believed (a wrong point) and the last estimate is kept.
    """

    def __init__(self, calibration, open_tol: float = 0.03, max_turn_deg: float = 25.0):
        self.calibration = calibration
        self.open_tol = float(open_tol)
        self.max_turn = np.radians(max_turn_deg)
        pts = calibration.model.points(zero_joints())  # palm frame, wrist at the origin
        self._v = {f: calibration.palm_R @ np.asarray(pts[f], float) for f in _OPEN}
        self.R = np.asarray(calibration.palm_R, float)

    def update(self, xyz: dict) -> HandPose | None:
        """This frame's palm pose, or None without a wrist point. xyz: name -> (3,) mm or None."""
        w = xyz.get("wrist")
        if w is None:
            return None
        w = np.asarray(w, float)
        src, dst = [], []
        for f in _OPEN:
            p = xyz.get(f)
            if p is None:
                continue
            u = np.asarray(p, float) - w
            v = self._v[f]
            if abs(np.linalg.norm(u) - np.linalg.norm(v)) <= self.open_tol * np.linalg.norm(v):
                src.append(v)
                dst.append(u)
        if len(src) >= 2:
            A, B = np.asarray(src), np.asarray(dst)
            U, _, Vt = np.linalg.svd(B.T @ A)
            D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
            dR = U @ D @ Vt  # maps the calibrated open vectors onto the observed ones
            angle = np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))
            if angle <= self.max_turn:
                self.R = dR @ self.calibration.palm_R
        return HandPose(self.R, w)
