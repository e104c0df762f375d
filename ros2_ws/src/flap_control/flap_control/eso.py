"""Finite-time extended state observer of docs/model.md section 4.4 (position; only p is measured).

World frame (ENU, z up), per axis i (x, y, z), with the estimation error e = p_o - p (m):

    p_o' = v_o - G_p sig^((rho_e + 1)/2)(e)
    m v_o' = m u_t - m g e3 - G_v sig^((rho_e + 1)/2)(e) + z
    z'   = -G_z sig^(rho_e)(e),          sig^a(x) = sgn(x) |x|^a

p_o (m), v_o (m/s): estimated position and velocity; z (N): lumped disturbance m f_a + dF.
u_t (m/s^2) is the trajectory controller's virtual input (an acceleration, docs/model.md 4.5), so the
commanded force is m u_t: docs/model.md writes the force term as "u_t"; we multiply by the mass m (kg)
because u_t is an acceleration everywhere else. The observer is stepped on each position sample
(the mocap rate: 100 Hz in simulation and on the robot) with dt_s from the stamps, integrated by
explicit Euler in substeps of at most step_s (1 ms: the observer runs at 1 kHz, docs/model.md 4.4) with
the measurement held over the interval.
"""
from __future__ import annotations

import math


def sig(x: float, a: float) -> float:
    """sig^a(x) = sgn(x) |x|^a (scalar)."""
    return math.copysign(abs(x) ** a, x) if x != 0.0 else 0.0


class ExtendedStateObserver:
    """ESO state per axis; update(t_ns, p) steps it to the sample's time.

    Gains G_p, G_v, G_z are diagonals (3,), rho_e in (0, 1]; mass_kg and g_m_s2 from the robot.
    Initialised at the first sample: p_o = p, v_o = 0, z = 0. A gap longer than max_gap_s restarts it.
    """

    __slots__ = ('G_p', 'G_v', 'G_z', 'rho_e', 'mass_kg', 'g', 'max_gap_s', 'max_dt_s', 'step_s', 'u_t',
                 'p_o', 'v_o', 'z', '_t_ns', '_a1', '_a0')

    def __init__(self, G_p, G_v, G_z, rho_e: float, mass_kg: float, g_m_s2: float,
                 max_gap_s: float = 0.2, max_dt_s: float = 0.02, step_s: float = 1e-3):
        self.G_p = [float(v) for v in G_p]
        self.G_v = [float(v) for v in G_v]
        self.G_z = [float(v) for v in G_z]
        if not 0.0 < rho_e <= 1.0:
            raise ValueError(f'ESO rho_e must be in (0, 1], got {rho_e}')
        if mass_kg <= 0.0:
            raise ValueError(f'ESO mass_kg must be > 0, got {mass_kg}')
        self.rho_e, self.mass_kg, self.g = float(rho_e), float(mass_kg), float(g_m_s2)
        self._a1 = 0.5 * (self.rho_e + 1.0)
        self._a0 = self.rho_e
        self.max_gap_s, self.max_dt_s, self.step_s = float(max_gap_s), float(max_dt_s), float(step_s)
        self.u_t = [0.0, 0.0, self.g]          # virtual input held between control ticks, m/s^2
        self.reset()

    def reset(self) -> None:
        self._t_ns = None
        self.p_o = [0.0, 0.0, 0.0]
        self.v_o = [0.0, 0.0, 0.0]
        self.z = [0.0, 0.0, 0.0]

    @property
    def initialised(self) -> bool:
        return self._t_ns is not None

    @property
    def time_ns(self):
        """Stamp (ns) of the sample the state is at; None before the first."""
        return self._t_ns

    def set_input(self, u_t) -> None:
        """Virtual input u_t (world, m/s^2) applied from now on (the last control tick's)."""
        self.u_t = [float(u_t[0]), float(u_t[1]), float(u_t[2])]

    def update(self, t_ns: int, px: float, py: float, pz: float):
        """Step to the position sample (m, world) at t_ns; returns (p_o, v_o, z) lists."""
        p = (px, py, pz)
        if self._t_ns is None or (t_ns - self._t_ns) * 1e-9 > self.max_gap_s:
            self._t_ns = t_ns
            self.p_o = [float(px), float(py), float(pz)]
            self.v_o = [0.0, 0.0, 0.0]
            self.z = [0.0, 0.0, 0.0]
            return self.p_o, self.v_o, self.z
        dt = (t_ns - self._t_ns) * 1e-9
        if dt <= 0.0:
            return self.p_o, self.v_o, self.z
        self._t_ns = t_ns
        dt = min(dt, self.max_dt_s)
        n = max(1, int(math.ceil(dt / self.step_s - 1e-9)))
        dt /= n
        m, a1, a0 = self.mass_kg, self._a1, self._a0
        po, vo, z, u = self.p_o, self.v_o, self.z, self.u_t
        for k in range(n * 3):
            i = k % 3
            e = po[i] - p[i]
            if e > 0.0:
                s1, s0 = e ** a1, e ** a0
            elif e < 0.0:
                s1, s0 = -((-e) ** a1), -((-e) ** a0)
            else:
                s1 = s0 = 0.0
            grav = self.g if i == 2 else 0.0
            dp = vo[i] - self.G_p[i] * s1
            dv = u[i] - grav + (z[i] - self.G_v[i] * s1) / m
            dz = -self.G_z[i] * s0
            po[i] += dt * dp
            vo[i] += dt * dv
            z[i] += dt * dz
        return po, vo, z
