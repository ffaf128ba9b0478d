"""Constant-velocity Kalman filter of one image point (paper §3.1, eq. 1-5), on cv2.KalmanFilter.

The paper's state is x(k) = [r c vr vc]^T (eq. 1) with the plant
x(k+1) = A x(k) + w(k) (eq. 2), A = [[1,0,T,0],[0,1,0,T],[0,0,1,0],[0,0,0,1]]
(eq. 3), and the measurement z(k) = H x(k) + v(k) (eq. 4), H = [[1,0,0,0],[0,1,0,0]]
(eq. 5); w ~ N(0, Q), v ~ N(0, R). The two image coordinates are treated
alike, so here the state is ordered [u v vu vv] (column, row: DESIGN.md's image
convention) with the very same A and H. Positions are px, velocities px per
sampling interval T.
"""

from __future__ import annotations

import cv2
import numpy as np


def transition_matrix(dt: float) -> np.ndarray:
    """Eq. 3: A, shape (4, 4), for the sampling interval T = ``dt``."""
    return np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1]], np.float32)


def measurement_matrix() -> np.ndarray:
    """Eq. 5: H, shape (2, 4)."""
    return np.array([[1, 0, 0, 0], [0, 1, 0, 0]], np.float32)


def transition_matrix_ca(dt: float) -> np.ndarray:
    """Beyond the paper: constant acceleration, state [u v vu vv au av], shape (6, 6)."""
    A = np.eye(6, dtype=np.float32)
    A[0, 2] = A[1, 3] = A[2, 4] = A[3, 5] = dt
    A[0, 4] = A[1, 5] = 0.5 * dt * dt
    return A


class PointKalman:
    """One point's filter. ``q_pos``/``q_vel``: std of w on position (px) and velocity
    (px/T); ``r_meas``: std of v (px). Q and R are diagonal. With ``q_acc`` (px/T^2) the
    state also holds an acceleration (constant-acceleration model, beyond the paper)."""

    def __init__(self, dt: float = 1.0, q_pos: float = 1.0, q_vel: float = 1.0, r_meas: float = 1.0,
                 q_acc: float | None = None):
        n = 4 if q_acc is None else 6
        kf = cv2.KalmanFilter(n, 2, 0, cv2.CV_32F)
        kf.transitionMatrix = transition_matrix(dt) if n == 4 else transition_matrix_ca(dt)
        H = np.zeros((2, n), np.float32)
        H[0, 0] = H[1, 1] = 1.0
        kf.measurementMatrix = H
        q = [q_pos**2, q_pos**2, q_vel**2, q_vel**2] + ([] if n == 4 else [q_acc**2, q_acc**2])
        kf.processNoiseCov = np.diag(q).astype(np.float32)
        kf.measurementNoiseCov = np.diag([r_meas**2, r_meas**2]).astype(np.float32)
        self.kf = kf
        self.n = n
        self._init_vel_std = 4.0 * max(q_vel, 1.0)
        self._init_acc_std = 4.0 * max(q_acc or 0.0, 0.5)

    def set_axis_noise(self, axis, gain: float) -> None:
        """Make Q anisotropic: each block's std ``gain`` times larger along the unit image
        direction ``axis`` and ``gain`` times smaller across it (a finger of II-IV flexes in a
        plane nearly perpendicular to the image, so its tip moves along its axis)."""
        a = np.asarray(axis, float) / max(float(np.linalg.norm(axis)), 1e-12)
        Rm = np.array([[a[0], -a[1]], [a[1], a[0]]])
        Q = self.kf.processNoiseCov.astype(np.float64).copy()
        for i in range(0, self.n, 2):
            q2 = float(Q[i, i])
            Q[i:i + 2, i:i + 2] = Rm @ np.diag([q2 * gain**2, q2 / gain**2]) @ Rm.T
        self.kf.processNoiseCov = Q.astype(np.float32)

    def init(self, uv, r_std: float | None = None) -> None:
        """Start at position ``uv`` (px) with zero velocity."""
        kf = self.kf
        x = np.zeros((self.n, 1), np.float32)
        x[0, 0], x[1, 0] = uv[0], uv[1]
        kf.statePost = x
        ps = float(r_std if r_std is not None else np.sqrt(kf.measurementNoiseCov[0, 0]))
        vs = self._init_vel_std
        d = [ps**2, ps**2, vs**2, vs**2] + ([] if self.n == 4 else [self._init_acc_std**2] * 2)
        kf.errorCovPost = np.diag(d).astype(np.float32)
        kf.statePre = kf.statePost.copy()
        kf.errorCovPre = kf.errorCovPost.copy()

    def predict(self) -> np.ndarray:
        """Eq. 2 without noise: x(k+1|k) = A x(k|k), P(k+1|k) = A P A^T + Q; returns z(k+1|k), shape (2,), px.

        Until :meth:`correct` is called the prediction is also the posterior, so a
        frame without a measurement simply coasts."""
        # (cv2.KalmanFilter.predict itself copies the prediction into statePost/errorCovPost)
        return self.kf.predict()[:2, 0].astype(np.float64)

    def innovation_cov(self) -> np.ndarray:
        """S = H P(k+1|k) H^T + R, shape (2, 2), px^2."""
        # H = [I 0] picks P's position block: the very float32 values H P H^T gives
        return (self.kf.errorCovPre[:2, :2] + self.kf.measurementNoiseCov).astype(np.float64)

    def correct(self, z) -> np.ndarray:
        """Fuse measurement ``z`` = (u, v) px; returns the corrected position, shape (2,)."""
        self.kf.correct(np.array([[z[0]], [z[1]]], np.float32))
        return self.kf.statePost[:2, 0].astype(np.float64)

    @property
    def position(self) -> np.ndarray:
        return self.kf.statePost[:2, 0].astype(np.float64)

    @property
    def velocity(self) -> np.ndarray:
        return self.kf.statePost[2:4, 0].astype(np.float64)

    @property
    def predicted(self) -> np.ndarray:
        return self.kf.statePre[:2, 0].astype(np.float64)
