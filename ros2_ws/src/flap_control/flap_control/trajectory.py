"""Trajectory controllers of docs/model.md section 4.5, chosen by name: 'u_t1', 'u_t2', 'u_t3'.

World frame (ENU, z up). Inputs: estimated p_o (m), v_o (m/s) and disturbance z (N) from the ESO,
desired p_d (m), v_d (m/s), v_d_dot (m/s^2), the current attitude R (body->world) and the step
dt_s (s). Output: the virtual input u_t (m/s^2, world), an acceleration whose direction the body
Z axis follows and whose norm sets the flapping frequency (docs/model.md 4.6). Gains are diagonals (3,).

    e_p = p_d - p_o, e_v = v_d - v_o
    u_t1 = K_s sig^rho_s(s) + K_ep tanh(K_p e_p) + K_ev e_v + K_eI R e_I + v_d_dot - z/m + g e3,
           s = c_s tanh(K_p e_p) + K_v e_v,   e_I' = proj_{e_Ib}( R^T (K_Ip e_p + K_Iv e_v) )  (body)
    u_t2 = K_ep2 tanh(K_p2 e_p) + K_ev2 e_v  [+ v_d_dot + g e3 when feedforward: true]
    u_t3 = K_s3 sgn(s3) + K_ep3 e_p + K_ev3 e_v + v_d_dot + g e3,  s3 = e_p + K_v3 e_v

u_t2 as printed in docs/model.md has no gravity term, so it cannot hover on its own (its steady state sits
where K_ep2 tanh(K_p2 e_p) = g, metres below the target); config `u_t2.feedforward` (default true)
adds v_d_dot + g e3, the same feed-forward the other two laws carry. The projection keeps |e_I| <= e_Ib
(the outward component of e_I' is removed on the boundary; the integral is then clipped to the ball).
"""
from __future__ import annotations

import math

import numpy as np

E3 = np.array([0.0, 0.0, 1.0])


def sig(x: np.ndarray, a: float) -> np.ndarray:
    """sig^a(x) = sgn(x) |x|^a per entry."""
    return np.sign(x) * np.abs(x) ** a


def project_ball(e_I: np.ndarray, rate: np.ndarray, bound: float) -> np.ndarray:
    """proj_{bound}(rate): the rate with its outward normal component removed when |e_I| >= bound."""
    n2 = float(e_I @ e_I)
    if n2 >= bound * bound:
        out = float(e_I @ rate)
        if out > 0.0:
            return rate - (out / n2) * e_I
    return rate


class TrajectoryController:
    """Interface: u_t(p_o, v_o, z, p_d, v_d, v_d_dot, R, dt_s) -> (3,) m/s^2 (world)."""

    name = ''

    def __init__(self, gains: dict, mass_kg: float, g_m_s2: float):
        self.gains = {k: (np.asarray(v, dtype=float) if isinstance(v, (list, tuple)) else v)
                      for k, v in gains.items()}
        self.mass_kg, self.g = float(mass_kg), float(g_m_s2)

    def reset(self) -> None:
        pass

    def u_t(self, p_o, v_o, z, p_d, v_d, v_d_dot, R, dt_s: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


class Ut1(TrajectoryController):
    """The proposed law with tanh saturation, sig^rho_s sliding term and projected body-frame integral."""

    name = 'u_t1'

    def __init__(self, gains, mass_kg, g_m_s2):
        super().__init__(gains, mass_kg, g_m_s2)
        self.e_I = np.zeros(3)

    def reset(self) -> None:
        self.e_I = np.zeros(3)

    def u_t(self, p_o, v_o, z, p_d, v_d, v_d_dot, R, dt_s):
        k = self.gains
        e_p = p_d - p_o
        e_v = v_d - v_o
        th = np.tanh(k['K_p'] * e_p)
        s = k['c_s'] * th + k['K_v'] * e_v
        u = (k['K_s'] * sig(s, k['rho_s']) + k['K_ep'] * th + k['K_ev'] * e_v + k['K_eI'] * (R @ self.e_I)
             + v_d_dot - z / self.mass_kg + self.g * E3)
        if dt_s > 0.0:
            rate = R.T @ (k['K_Ip'] * e_p + k['K_Iv'] * e_v)
            e_Ib = k['e_Ib']
            e_I = self.e_I + dt_s * project_ball(self.e_I, rate, e_Ib)
            n = math.sqrt(float(e_I @ e_I))
            self.e_I = e_I * (e_Ib / n) if n > e_Ib else e_I
        return u


class Ut2(TrajectoryController):
    """Saturated PD."""

    name = 'u_t2'

    def u_t(self, p_o, v_o, z, p_d, v_d, v_d_dot, R, dt_s):
        k = self.gains
        e_p = p_d - p_o
        e_v = v_d - v_o
        u = k['K_ep2'] * np.tanh(k['K_p2'] * e_p) + k['K_ev2'] * e_v
        if k.get('feedforward', True):
            u = u + v_d_dot + self.g * E3
        return u


class Ut3(TrajectoryController):
    """Sliding mode with a sign switching term."""

    name = 'u_t3'

    def u_t(self, p_o, v_o, z, p_d, v_d, v_d_dot, R, dt_s):
        k = self.gains
        e_p = p_d - p_o
        e_v = v_d - v_o
        s3 = e_p + k['K_v3'] * e_v
        return k['K_s3'] * np.sign(s3) + k['K_ep3'] * e_p + k['K_ev3'] * e_v + v_d_dot + self.g * E3


TRAJECTORY_CONTROLLERS = {'u_t1': Ut1, 'u_t2': Ut2, 'u_t3': Ut3}


def make_trajectory_controller(name: str, gains: dict, mass_kg: float, g_m_s2: float) -> TrajectoryController:
    """The trajectory controller called `name` with its gain dict (config/control.yaml section `name`)."""
    try:
        cls = TRAJECTORY_CONTROLLERS[name]
    except KeyError:
        raise ValueError(f'unknown trajectory controller {name!r}: choose one of {sorted(TRAJECTORY_CONTROLLERS)}') from None
    return cls(gains, mass_kg, g_m_s2)
