"""Desired attitude from the virtual input u_t, docs/model.md section 4.6 (first two items).

    R_d\\Z = I + hat(k) + (1 - c)/(s^2 + eps_k) hat(k)^2,  k = e3 x u_hat, c = e3 . u_hat, s = |k|
    R_d   = R_d\\Z R_Z,   R_Z = rotation about body Z aligning d_T with the desired horizontal velocity

u_t (m/s^2) and v_d (m/s) are world-frame (ENU); R_d maps body (FLU) to world. d_T is the
flight-mode direction in the body frame ([1, 0, 0] ventral, [0, 1, 0] lateral).

Singular cases (guarded):
- |u_t| ~ 0 (below u_min): no thrust direction; keep the last tilt (initially upright).
- u_t opposite e3 (c ~ -1, s ~ 0): the formula divides 0 by ~0; a half turn about the axis
  perpendicular to e3 nearest to the last tilt axis is used, so R_d stays a rotation.
- zero horizontal desired velocity (|v_d,h| < v_min): keep the last heading angle (initially 0).
"""
from __future__ import annotations

import math

import numpy as np

from flap_msgs_py.so3 import hat

E3 = np.array([0.0, 0.0, 1.0])


def tilt_rotation(u_hat: np.ndarray, eps_k: float, fallback_axis=(1.0, 0.0, 0.0)) -> np.ndarray:
    """R_d\\Z: the rotation taking e3 to the unit vector u_hat (formula of docs/model.md 4.6)."""
    k = np.cross(E3, u_hat)
    c = float(u_hat[2])
    s2 = float(k @ k)
    if c < 0.0 and s2 < 1e-12:
        a = np.asarray(fallback_axis, dtype=float)
        a = a - a[2] * E3
        n = math.sqrt(float(a @ a))
        a = np.array([1.0, 0.0, 0.0]) if n < 1e-9 else a / n
        return 2.0 * np.outer(a, a) - np.eye(3)         # half turn about a
    K = hat(k)
    return np.eye(3) + K + ((1.0 - c) / (s2 + eps_k)) * (K @ K)


def rot_z(angle_rad: float) -> np.ndarray:
    """Rotation about Z by angle_rad."""
    ca, sa = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])


class DesiredAttitude:
    """Stateful R_d generator (keeps the last tilt axis and heading for the singular cases).

    eps_k: regulariser of the tilt formula; u_min_m_s2, v_min_m_s: thresholds of the guards.
    """

    def __init__(self, d_T, eps_k: float, u_min_m_s2: float, v_min_m_s: float):
        d = np.asarray(d_T, dtype=float)
        d = d - d[2] * E3
        n = float(np.linalg.norm(d))
        if n < 1e-9:
            raise ValueError(f'd_T {list(d_T)} has no component in the body X-Y plane')
        self.d_T = d / n
        self.eps_k, self.u_min, self.v_min = float(eps_k), float(u_min_m_s2), float(v_min_m_s)
        self.reset()

    def reset(self) -> None:
        self.u_hat = E3.copy()
        self.heading_rad = 0.0
        self.R_tilt = np.eye(3)

    def __call__(self, u_t, v_d) -> np.ndarray:
        """R_d (3x3) for the virtual input u_t (m/s^2) and desired velocity v_d (m/s), world frame."""
        u = np.asarray(u_t, dtype=float)
        nu = math.sqrt(float(u @ u))
        if nu >= self.u_min and math.isfinite(nu):
            axis = np.cross(E3, self.u_hat)
            self.u_hat = u / nu
            self.R_tilt = tilt_rotation(self.u_hat, self.eps_k, axis if axis @ axis > 1e-12 else (1.0, 0.0, 0.0))
        Rt = self.R_tilt
        v = np.asarray(v_d, dtype=float)
        vh = math.hypot(float(v[0]), float(v[1]))
        if vh >= self.v_min:
            # desired velocity in the tilted frame, projected on its X-Y plane
            vb = Rt.T @ v
            if math.hypot(vb[0], vb[1]) >= 1e-9:
                self.heading_rad = math.atan2(vb[1], vb[0]) - math.atan2(self.d_T[1], self.d_T[0])
        return Rt @ rot_z(self.heading_rad)
