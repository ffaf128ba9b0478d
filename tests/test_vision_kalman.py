"""The constant-velocity Kalman filter of paper §3.1 against eq. 1-5 computed by hand."""

import numpy as np
import pytest

from handmimic.vision.kalman import PointKalman, measurement_matrix, transition_matrix


def test_matrices_are_eq3_and_eq5():
    T = 0.5
    A = transition_matrix(T)
    np.testing.assert_array_equal(A, [[1, 0, T, 0], [0, 1, 0, T], [0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(measurement_matrix(), [[1, 0, 0, 0], [0, 1, 0, 0]])


@pytest.mark.parametrize("dt", [1.0, 0.25])
def test_predict_and_correct_match_the_equations(dt):
    rng = np.random.default_rng(0)
    q_pos, q_vel, r = 0.7, 1.3, 2.0
    kf = PointKalman(dt, q_pos, q_vel, r)
    kf.init((100.0, 50.0), r_std=3.0)
    # a velocity, so that eq. 2 has something to propagate
    kf.kf.statePost[2:, 0] = np.array([4.0, -2.0], np.float32)
    A = transition_matrix(dt).astype(float)
    H = measurement_matrix().astype(float)
    Q = np.diag([q_pos**2, q_pos**2, q_vel**2, q_vel**2])
    R = np.diag([r**2, r**2])
    x = kf.kf.statePost.astype(float).copy()
    P = kf.kf.errorCovPost.astype(float).copy()
    for _ in range(5):
        # eq. 2 (noise-free prediction) and the covariance A P A^T + Q
        x_pred = A @ x
        P_pred = A @ P @ A.T + Q
        z_pred = kf.predict()
        np.testing.assert_allclose(z_pred, (H @ x_pred)[:, 0], rtol=1e-5, atol=1e-4)
        np.testing.assert_allclose(kf.kf.errorCovPre, P_pred, rtol=1e-5, atol=1e-4)
        np.testing.assert_allclose(kf.innovation_cov(), H @ P_pred @ H.T + R, rtol=1e-5, atol=1e-4)
        # eq. 4 measurement and the standard update
        z = (H @ x_pred)[:, 0] + rng.normal(0, r, 2)
        S = H @ P_pred @ H.T + R
        K = P_pred @ H.T @ np.linalg.inv(S)
        x = x_pred + K @ (z[:, None] - H @ x_pred)
        P = (np.eye(4) - K @ H) @ P_pred
        got = kf.correct(z)
        np.testing.assert_allclose(got, x[:2, 0], rtol=1e-5, atol=1e-3)
        np.testing.assert_allclose(kf.kf.errorCovPost, P, rtol=1e-4, atol=1e-3)


def test_constant_velocity_is_followed_exactly():
    kf = PointKalman(1.0, 0.5, 0.5, 0.5)
    kf.init((10.0, 20.0))
    for k in range(1, 30):
        kf.predict()
        kf.correct((10.0 + 3 * k, 20.0 - 1 * k))
    np.testing.assert_allclose(kf.velocity, [3.0, -1.0], atol=0.05)
    np.testing.assert_allclose(kf.predict(), [10 + 3 * 30, 20 - 30], atol=0.1)


def test_coasting_keeps_the_prediction():
    kf = PointKalman()
    kf.init((5.0, 5.0))
    kf.kf.statePost[2:, 0] = np.array([1.0, 2.0], np.float32)
    kf.predict()
    np.testing.assert_allclose(kf.position, [6.0, 7.0], atol=1e-5)
    kf.predict()
    np.testing.assert_allclose(kf.position, [7.0, 9.0], atol=1e-5)
