"""Differential tracker of MODEL.md section 4.6: smooths R_d to give Omega_d and its derivative.

    R_f' = R_f hat(Omega_f)
    Omega_f' = -K_wf Omega_f - k_Rf e_Rf,   e_Rf = 1/2 (G_f R_d^T R_f - R_f^T R_d G_f)^vee

R_f, R_d: body->world rotations; Omega_f (rad/s) and Omega_f' (rad/s^2) in the body frame of R_f.
Stepped at dt_s = 1 ms (MODEL.md: 1 kHz): semi-implicit Euler for Omega_f, the exponential map for
R_f, and Gram-Schmidt re-orthonormalisation of R_f every step so it stays on SO(3). The outputs
(R_f, Omega_f, Omega_f') are the attitude setpoint (R_d, Omega_d, Omega_d_dot) of the attitude loop.
Scalar math (lists) where that beats 3x3 numpy calls.
"""
from __future__ import annotations

import math

import numpy as np


class DifferentialTracker:
    """K_wf (1/s), k_Rf (1/s^2), G_f diagonal (3,), dt_s the internal step (s)."""

    def __init__(self, K_wf: float, k_Rf: float, G_f=(1.0, 1.0, 1.0), dt_s: float = 1e-3):
        if dt_s <= 0.0:
            raise ValueError(f'tracker dt_s must be > 0, got {dt_s}')
        self.K_wf, self.k_Rf, self.dt_s = float(K_wf), float(k_Rf), float(dt_s)
        self.G_f = [float(v) for v in G_f]
        self.reset()

    def reset(self, R0=None) -> None:
        self.R_f = np.eye(3) if R0 is None else np.array(R0, dtype=float)
        self.Omega_f = np.zeros(3)
        self.Omega_f_dot = np.zeros(3)
        self.initialised = R0 is not None

    def step(self, R_d, n_steps: int = 1):
        """Advance n_steps internal steps towards R_d (held); returns (R_f, Omega_f, Omega_f_dot)."""
        if not self.initialised:
            self.reset(R_d)
        Rf = [list(r) for r in self.R_f]
        Rd = [list(r) for r in np.asarray(R_d, dtype=float)]
        w = [float(v) for v in self.Omega_f]
        Kw, kR, dt = self.K_wf, self.k_Rf, self.dt_s
        g0, g1, g2 = self.G_f
        wd = [0.0, 0.0, 0.0]
        for _ in range(n_steps):
            # M = R_d^T R_f
            M = [[Rd[0][i] * Rf[0][j] + Rd[1][i] * Rf[1][j] + Rd[2][i] * Rf[2][j] for j in range(3)] for i in range(3)]
            # e = 1/2 vee(G M - M^T G)
            e0 = 0.5 * (g2 * M[2][1] - g1 * M[1][2])
            e1 = 0.5 * (g0 * M[0][2] - g2 * M[2][0])
            e2 = 0.5 * (g1 * M[1][0] - g0 * M[0][1])
            wd = [-Kw * w[0] - kR * e0, -Kw * w[1] - kR * e1, -Kw * w[2] - kR * e2]
            w = [w[0] + dt * wd[0], w[1] + dt * wd[1], w[2] + dt * wd[2]]
            # R_f <- R_f exp(hat(w dt))
            x, y, z = w[0] * dt, w[1] * dt, w[2] * dt
            th2 = x * x + y * y + z * z
            if th2 < 1e-16:
                a, b = 1.0, 0.5
            else:
                th = math.sqrt(th2)
                a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
            # E = I + a K + b K^2, K = hat(x, y, z)
            E = [[1.0 - b * (y * y + z * z), -a * z + b * x * y, a * y + b * x * z],
                 [a * z + b * x * y, 1.0 - b * (x * x + z * z), -a * x + b * y * z],
                 [-a * y + b * x * z, a * x + b * y * z, 1.0 - b * (x * x + y * y)]]
            Rf = [[Rf[i][0] * E[0][j] + Rf[i][1] * E[1][j] + Rf[i][2] * E[2][j] for j in range(3)] for i in range(3)]
            Rf = _gram_schmidt_columns(Rf)
        self.R_f = np.array(Rf)
        self.Omega_f = np.array(w)
        self.Omega_f_dot = np.array(wd)
        return self.R_f, self.Omega_f, self.Omega_f_dot


def _gram_schmidt_columns(R):
    """Re-orthonormalise a nearly orthonormal 3x3 (list of rows): columns x, y orthonormal, z = x cross y."""
    x0, x1, x2 = R[0][0], R[1][0], R[2][0]
    n = 1.0 / math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    x0, x1, x2 = x0 * n, x1 * n, x2 * n
    y0, y1, y2 = R[0][1], R[1][1], R[2][1]
    d = x0 * y0 + x1 * y1 + x2 * y2
    y0, y1, y2 = y0 - d * x0, y1 - d * x1, y2 - d * x2
    n = 1.0 / math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0, y1, y2 = y0 * n, y1 * n, y2 * n
    z0, z1, z2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    return [[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]]
