"""SO(3) attitude errors of docs/model.md section 4.2: the project's ONE implementation of Psi.

Conventions: R maps body vectors to world (v_world = R v_body), body frame FLU (X ventral, Y left,
Z cephalad), world ENU. Angular velocities Omega, Omega_d are body-frame rad/s; Omega_d_dot rad/s^2.
G is the diagonal weight matrix of the error function (docs/model.md: G = diag(1, 1, 1)), passed as
its diagonal (3,).

    Psi(R, R_d)  = 1/2 tr[G (I - R_d^T R)]                                  (dimensionless, in [0, 2] for G = I)
    e_R          = 1/2 (G R_d^T R - R^T R_d G)^vee                          (rad-like, body)
    e_Omega      = Omega - R^T R_d Omega_d                                  (rad/s, body)
    alpha_d      = -hat(Omega) R^T R_d Omega_d + R^T R_d Omega_d_dot        (rad/s^2, body)
    e_A          = e_Omega + c e_R                                          (rad/s, body)

numpy only; no ROS.
"""
from __future__ import annotations

import math

import numpy as np

_ONES = np.ones(3)


def hat(w) -> np.ndarray:
    """(3,) vector -> 3x3 skew-symmetric matrix with hat(w) v = w x v."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(S) -> np.ndarray:
    """3x3 skew-symmetric matrix -> (3,) vector; inverse of hat (uses the antisymmetric part)."""
    return np.array([0.5 * (S[2, 1] - S[1, 2]), 0.5 * (S[0, 2] - S[2, 0]), 0.5 * (S[1, 0] - S[0, 1])])


def psi(R, R_d, G=None) -> float:
    """Attitude error function Psi(R, R_d) = 1/2 tr[G (I - R_d^T R)] (docs/model.md 4.2).

    R, R_d: 3x3 body->world rotations. G: diagonal (3,) of the weight (default ones).
    For G = I, Psi = 1 - cos(angle of R_d^T R) in [0, 2].
    """
    g = _ONES if G is None else np.asarray(G, dtype=float)
    # diag(R_d^T R)_i = sum_k R_d[k, i] R[k, i]
    d = np.einsum('ki,ki->i', R_d, R)
    return float(0.5 * np.dot(g, 1.0 - d))


def psi_series(R, R_d, G=None) -> np.ndarray:
    """Psi for stacks of rotations: R, R_d of shape (N, 3, 3) -> (N,) (for metrics and plots)."""
    g = _ONES if G is None else np.asarray(G, dtype=float)
    d = np.einsum('nki,nki->ni', np.asarray(R_d, dtype=float), np.asarray(R, dtype=float))
    return 0.5 * (1.0 - d) @ g


def e_R(R, R_d, G=None) -> np.ndarray:
    """Attitude error vector e_R = 1/2 (G R_d^T R - R^T R_d G)^vee (body frame, docs/model.md 4.2)."""
    g = _ONES if G is None else np.asarray(G, dtype=float)
    M = R_d.T @ R                      # R_d^T R
    GM = g[:, None] * M                # G M
    # (G M - M^T G) is skew; vee of it, halved
    S = GM - GM.T
    return 0.5 * np.array([S[2, 1], S[0, 2], S[1, 0]])


def e_Omega(R, R_d, Omega, Omega_d) -> np.ndarray:
    """Angular-velocity error e_Omega = Omega - R^T R_d Omega_d (body frame, rad/s)."""
    return np.asarray(Omega, dtype=float) - R.T @ (R_d @ np.asarray(Omega_d, dtype=float))


def alpha_d(R, R_d, Omega, Omega_d, Omega_d_dot) -> np.ndarray:
    """Desired angular acceleration in the body frame (rad/s^2, docs/model.md 4.2):
    alpha_d = -hat(Omega) R^T R_d Omega_d + R^T R_d Omega_d_dot."""
    Q = R.T @ R_d
    w = Q @ np.asarray(Omega_d, dtype=float)
    return -np.cross(np.asarray(Omega, dtype=float), w) + Q @ np.asarray(Omega_d_dot, dtype=float)


def e_A(e_Omega_vec, e_R_vec, c: float) -> np.ndarray:
    """Sliding variable e_A = e_Omega + c e_R (body, rad/s); c is docs/model.md's c (11 in the authors' code)."""
    return np.asarray(e_Omega_vec, dtype=float) + c * np.asarray(e_R_vec, dtype=float)


def expm_so3(w) -> np.ndarray:
    """Rodrigues: exp(hat(w)) for a rotation vector w (rad)."""
    w = np.asarray(w, dtype=float)
    th = math.sqrt(float(w @ w))
    K = hat(w)
    if th < 1e-9:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + (math.sin(th) / th) * K + ((1.0 - math.cos(th)) / (th * th)) * (K @ K)


def orthonormalize(R) -> np.ndarray:
    """Nearest rotation to a nearly orthonormal R (polar decomposition via SVD, det fixed to +1)."""
    U, _, Vt = np.linalg.svd(R)
    D = np.eye(3)
    D[2, 2] = np.sign(np.linalg.det(U @ Vt))
    return U @ D @ Vt


def is_rotation(R, tol: float = 1e-9) -> bool:
    """True when R^T R = I and det R = +1 within tol."""
    R = np.asarray(R, dtype=float)
    return bool(np.allclose(R.T @ R, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol)
