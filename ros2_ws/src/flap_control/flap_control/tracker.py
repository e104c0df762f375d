"""Differential tracker of docs/model.md section 4.6: smooths R_d to give Omega_d and its derivative.

    R_f' = R_f hat(Omega_f)
    Omega_f' = -K_wf Omega_f - k_Rf e_Rf,   e_Rf = 1/2 (G_f R_d^T R_f - R_f^T R_d G_f)^vee

R_f, R_d: body->world rotations; Omega_f (rad/s) and Omega_f' (rad/s^2) in the body frame of R_f.
Stepped at dt_s = 1 ms (docs/model.md: 1 kHz): semi-implicit Euler for Omega_f, the exponential map
(Rodrigues) for R_f, and Gram-Schmidt re-orthonormalisation of R_f every step so it stays on SO(3).
The outputs (R_f, Omega_f, Omega_f') are the attitude setpoint (R_d, Omega_d, Omega_d_dot) of the
attitude loop. The inner loop is compiled with numba (cache=True) because it runs 1000 times per
simulated second; `tracker_steps_py` is the same loop in plain Python (reference for the tests).
"""
from __future__ import annotations

import math

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is pinned in requirements.txt
    njit = None


def tracker_steps_py(Rf, w, wd, Rd, Kw, kR, G, dt, n):
    """n tracker steps in place on Rf (3x3), w (3,), wd (3,) towards Rd (3x3)."""
    for _ in range(n):
        # M = R_d^T R_f
        M = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                M[i, j] = Rd[0, i] * Rf[0, j] + Rd[1, i] * Rf[1, j] + Rd[2, i] * Rf[2, j]
        e0 = 0.5 * (G[2] * M[2, 1] - G[1] * M[1, 2])
        e1 = 0.5 * (G[0] * M[0, 2] - G[2] * M[2, 0])
        e2 = 0.5 * (G[1] * M[1, 0] - G[0] * M[0, 1])
        wd[0] = -Kw * w[0] - kR * e0
        wd[1] = -Kw * w[1] - kR * e1
        wd[2] = -Kw * w[2] - kR * e2
        w[0] += dt * wd[0]
        w[1] += dt * wd[1]
        w[2] += dt * wd[2]
        x, y, z = w[0] * dt, w[1] * dt, w[2] * dt
        th2 = x * x + y * y + z * z
        if th2 < 1e-16:
            a, b = 1.0, 0.5
        else:
            th = math.sqrt(th2)
            a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
        E = np.empty((3, 3))
        E[0, 0] = 1.0 - b * (y * y + z * z)
        E[0, 1] = -a * z + b * x * y
        E[0, 2] = a * y + b * x * z
        E[1, 0] = a * z + b * x * y
        E[1, 1] = 1.0 - b * (x * x + z * z)
        E[1, 2] = -a * x + b * y * z
        E[2, 0] = -a * y + b * x * z
        E[2, 1] = a * x + b * y * z
        E[2, 2] = 1.0 - b * (x * x + y * y)
        N = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                N[i, j] = Rf[i, 0] * E[0, j] + Rf[i, 1] * E[1, j] + Rf[i, 2] * E[2, j]
        # Gram-Schmidt on the columns: x, then y orthogonalised, z = x cross y
        x0, x1, x2 = N[0, 0], N[1, 0], N[2, 0]
        s = 1.0 / math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 * s, x1 * s, x2 * s
        y0, y1, y2 = N[0, 1], N[1, 1], N[2, 1]
        d = x0 * y0 + x1 * y1 + x2 * y2
        y0, y1, y2 = y0 - d * x0, y1 - d * x1, y2 - d * x2
        s = 1.0 / math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
        y0, y1, y2 = y0 * s, y1 * s, y2 * s
        Rf[0, 0], Rf[1, 0], Rf[2, 0] = x0, x1, x2
        Rf[0, 1], Rf[1, 1], Rf[2, 1] = y0, y1, y2
        Rf[0, 2], Rf[1, 2], Rf[2, 2] = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0


tracker_steps = njit(cache=True, fastmath=False)(tracker_steps_py) if njit is not None else tracker_steps_py


class DifferentialTracker:
    """K_wf (1/s), k_Rf (1/s^2), G_f diagonal (3,), dt_s the internal step (s)."""

    def __init__(self, K_wf: float, k_Rf: float, G_f=(1.0, 1.0, 1.0), dt_s: float = 1e-3, compiled: bool = True):
        if dt_s <= 0.0:
            raise ValueError(f'tracker dt_s must be > 0, got {dt_s}')
        self.K_wf, self.k_Rf, self.dt_s = float(K_wf), float(k_Rf), float(dt_s)
        self.G_f = np.array([float(v) for v in G_f])
        self._steps = tracker_steps if compiled else tracker_steps_py
        self.reset()
        if compiled:
            self._load_kernel()

    def _load_kernel(self) -> None:
        """Load (or compile) the numba kernel now, with zero steps: the first call costs a cache load
        (0.3 s of CPU, seconds of wall time on a loaded machine), which must not fall on the first
        control tick of a real-time flight. No state changes."""
        self._steps(np.eye(3), np.zeros(3), np.zeros(3), np.eye(3), self.K_wf, self.k_Rf, self.G_f, self.dt_s, 0)

    def reset(self, R0=None) -> None:
        self.R_f = np.eye(3) if R0 is None else np.array(R0, dtype=float)
        self.Omega_f = np.zeros(3)
        self.Omega_f_dot = np.zeros(3)
        self.initialised = R0 is not None

    def step(self, R_d, n_steps: int = 1):
        """Advance n_steps internal steps towards R_d (held); returns copies of (R_f, Omega_f, Omega_f_dot)."""
        if not self.initialised:
            self.reset(R_d)
        self._steps(self.R_f, self.Omega_f, self.Omega_f_dot, np.ascontiguousarray(R_d, dtype=float),
                    self.K_wf, self.k_Rf, self.G_f, self.dt_s, int(n_steps))
        return self.R_f.copy(), self.Omega_f.copy(), self.Omega_f_dot.copy()
