"""Attitude controllers of docs/model.md section 4.3, chosen by name: 'tau1', 'tau2', 'tau3'.

All vectors are body-frame (FLU). Inputs: R (body->world), Omega (rad/s, filtered body rate),
desired R_d, Omega_d (rad/s, body of R_d) and Omega_d_dot (rad/s^2). Output: torque tau (N m, body).

    tau1 (PD):                 -k_R e_R - k_Omega e_Omega
    tau2 (robust adaptive):    tau1 + v1 + Omega x Jbar Omega + Jbar alpha_d,
                               v1 = -delta_b^2 e_A / (delta_b |e_A| + eps),
                               Jbar' = k_J/2 (-alpha_d e_A^T - e_A alpha_d^T + Omega Omega^T hat(e_A)
                                              - hat(e_A) Omega Omega^T - 2 sigma Jbar),  Jbar(0) = J0 I,
                               Jbar projected onto J_min I <= Jbar <= J_max I after every step
    tau3 (robust sliding mode): tau1 + v2, v2 = -k_v sgn(e_A)|e_A|^rho_v - delta_b^2 e_A / (delta_b |e_A| + eps)

e_R, e_Omega, alpha_d, e_A come from flap_msgs_py.so3 (docs/model.md 4.2).

Additions (AttitudeGains; each off by default, so the paper's laws stay available as they are; the
choices for the simulated X-wing: docs/control_tuning.md):
- feed-forward k_ff * Omega_d,body + k_ffa * alpha_d (Omega_d,body = R^T R_d Omega_d), low-passed at
  ff_cutoff_hz, added to every law's PD part (in position tasks Omega_d comes from the tracker, whose
  output carries the attitude loop's own 5-7 Hz motion: unfiltered, the feed-forward closes a second
  pitch loop there): this plant's rate answers the actuators through aerodynamic damping (a first-order
  lag, measured by `flap identify attitude`), so a desired rate needs a standing command the error
  feedback alone would only give with a standing error;
- tau3 boundary layer phi_v: sgn(e_A)|e_A|^rho_v -> e_A (e_A^2 + phi_v^2)^((rho_v - 1)/2) (smooth_power):
  the paper's term has infinite gain at e_A = 0, which turns any loop delay into a small limit cycle;
- error_form: the paper's |e_R| = sin(theta) (G = I) is zero again at the half turn, so a 180 deg
  step starts at a critical point and leaves it only on noise. 'half_angle': e_R -> 2 e_R /
  sqrt(1 + tr(R_d^T R)) = 2 sin(theta/2) n (larger than the paper's beyond small angles);
  'monotonic': the paper's e_R up to a quarter turn, beyond it the same direction with magnitude
  2 - sin(theta) (continuous, monotonic in theta, 2 at the half turn). tau2's Jbar is integrated
with the real controller step dt_s (explicit Euler, kept symmetric).

tau2's projection (not in docs/model.md; config/control.yaml attitude_node J_min, J_max, kg m^2): after each
Euler step Jbar's eigenvalues are clipped to [J_min, J_max] (the nearest matrix, in the Frobenius norm,
of the convex set J_min I <= J <= J_max I). The law alone keeps Jbar neither positive definite nor
small on this plant: its forcing is the product of e_A (= e_Omega + c e_R, several rad/s with the
flapping-frequency rocking of the filtered rate) with alpha_d and Omega Omega^T, indefinite, which
the sigma leak (k_J sigma = 2 1/s) balances only far above the body inertia (~1e-5 kg m^2,
config/robot.yaml). Measured (hover, u_t2, allocation k_pitch 0.25, k_yaw 0.1, k_roll -0.2): fed
the inputs of a calm tau1 flight (|Omega| < 1.7 rad/s), Jbar has a negative eigenvalue after 0.32 s
and its largest reaches 0.03 kg m^2; in closed loop the rocking grows with it (|Omega| 3-11 rad/s),
the largest eigenvalue reaches 0.7 after 1.5 s and 4.6 after 5 s, the term Omega x Jbar Omega gives
|tau| ~ 400 (tau1: < 0.6) and the robot falls (seeds 1-3: ground contact at 9.4, 6.6, 4.2 s). With
the projection the same runs fly 10 s with |tau| < 1.1. Since the true inertia lies
inside the bounds, the projection does not increase |Jbar - J| (the Lyapunov argument of the law is
kept); with k_J = 0 there is no adaptation and Jbar stays J0 I (tau2 = tau1 + v1 + the J0 terms).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flap_msgs_py import so3


@dataclass(frozen=True)
class AttitudeGains:
    """docs/model.md 4.3 gains. G (3,) diagonal of the error weight; c: e_A = e_Omega + c e_R."""

    G: tuple = (1.0, 1.0, 1.0)
    c: float = 11.0
    k_R: float = 2.0
    k_Omega: float = 0.2
    delta_b: float = 0.2
    eps: float = 0.1
    k_J: float = 0.1
    sigma: float = 20.0
    J0: float = 1e-4        # kg m^2, Jbar(0) = J0 I
    J_min: float = 1e-6     # kg m^2, smallest eigenvalue of tau2's Jbar (projection; ~1/10 of the body's smallest)
    J_max: float = 1e-3     # kg m^2, largest eigenvalue of tau2's Jbar (projection; 10 J0)
    k_v: float = 0.15
    rho_v: float = 0.5
    # Additions to the paper's laws (all off by default: the paper's law; see the module docstring).
    phi_v: float = 0.0              # rad/s, boundary layer of tau3's sgn(e_A)|e_A|^rho_v (0: the paper's)
    error_form: str = 'paper'       # 'paper': e_R of docs/model.md 4.2; 'half_angle': 2 e_R / sqrt(1 + tr(R_d^T R))
    k_ff: tuple = (0.0, 0.0, 0.0)   # N m per rad/s, feed-forward of the desired body rate (R^T R_d Omega_d)
    k_ffa: tuple = (0.0, 0.0, 0.0)  # N m per rad/s^2, feed-forward of the desired body acceleration alpha_d
    ff_cutoff_hz: tuple = (0.0, 0.0, 0.0)  # Hz, per-axis first-order low-pass of the feed-forward (0: none)
    lag_zero_hz: tuple = (0.0, 0.0, 0.0)   # Hz, per-axis lag compensator zero (0: none)
    lag_pole_hz: tuple = (0.0, 0.0, 0.0)   # Hz, its pole (below the zero: high-frequency gain pole/zero)

    def __post_init__(self):
        if not 0.0 < self.J_min <= self.J_max:
            raise ValueError(f'AttitudeGains: need 0 < J_min <= J_max (kg m^2), got J_min={self.J_min}, J_max={self.J_max}')
        if self.error_form not in ERROR_FORMS:
            raise ValueError(f'AttitudeGains: error_form {self.error_form!r}: choose one of {ERROR_FORMS}')


ERROR_FORMS = ('paper', 'half_angle', 'monotonic')
MONOTONIC_FLOOR = 1e-9      # 1, |e_R| below which 'monotonic' keeps e_R (at exactly pi its direction is undefined)
HALF_ANGLE_FLOOR = 1e-6     # 1, floor of 1 + tr(R_d^T R) in the half-angle error (theta = pi exactly: e_R = 0 anyway)


class LagCompensator:
    """Per-axis (s/w_z + 1)/(s/w_p + 1) on a torque (unity gain at DC, w_p/w_z above both corners): y = a u + x,
    x' = -w_p x + a (w_z - w_p) u, a = w_p/w_z, stepped exactly for a held input over dt_s. An axis with a zero
    or pole of 0 passes unchanged. The first step starts at the steady state of its input (no transient)."""

    def __init__(self, zero_hz, pole_hz):
        z = np.array([2.0 * math.pi * float(v) for v in zero_hz])
        p = np.array([2.0 * math.pi * float(v) for v in pole_hz])
        self.on = (z > 0.0) & (p > 0.0)
        self.wz, self.wp = np.where(self.on, z, 1.0), np.where(self.on, p, 1.0)
        self.a = np.where(self.on, self.wp / self.wz, 1.0)
        self.b = np.where(self.on, self.a * (self.wz - self.wp), 0.0)
        self.reset()

    def reset(self) -> None:
        self.x = None

    def step(self, u: np.ndarray, dt_s: float) -> np.ndarray:
        if self.x is None:
            self.x = self.b * u / self.wp
        y = self.a * u + self.x
        e = np.exp(-self.wp * max(dt_s, 0.0))
        self.x = e * self.x + (1.0 - e) * (self.b / self.wp) * u
        return np.where(self.on, y, u)


def smooth_power(x: np.ndarray, rho: float, phi: float) -> np.ndarray:
    """sgn(x)|x|^rho with a boundary layer of width phi: x (x^2 + phi^2)^((rho - 1)/2). phi = 0 is
    sgn(x)|x|^rho itself (infinite slope at 0 for rho < 1); phi > 0 is smooth, odd and monotonic,
    slope phi^(rho - 1) at 0, and within a factor (1 + phi^2/x^2)^((rho - 1)/2) of sgn(x)|x|^rho."""
    if phi <= 0.0:
        return np.sign(x) * np.abs(x) ** rho
    return x * (x * x + phi * phi) ** (0.5 * (rho - 1.0))


class AttitudeErrors:
    """The errors of docs/model.md 4.2 at one instant (body frame)."""

    __slots__ = ('e_R', 'e_Omega', 'alpha_d', 'e_A', 'psi', 'Omega_d_body')

    def __init__(self, R, Omega, R_d, Omega_d, Omega_d_dot, G, c, error_form: str = 'paper'):
        M = R_d.T @ R                   # R_d^T R
        Q = M.T                         # R^T R_d
        wq = Q @ Omega_d
        GM = G[:, None] * M
        S = GM - GM.T
        self.e_R = 0.5 * np.array([S[2, 1], S[0, 2], S[1, 0]])          # so3.e_R
        if error_form == 'half_angle':
            # |e_R| = sin(theta) (G = I) vanishes again at theta = pi; 2 e_R / sqrt(1 + tr M) =
            # 2 sin(theta/2) n keeps the small-angle gain and grows monotonically to 2 at pi
            self.e_R = self.e_R * (2.0 / math.sqrt(max(1.0 + float(np.trace(M)), HALF_ANGLE_FLOOR)))
        elif error_form == 'monotonic' and float(np.trace(M)) < 1.0:
            # beyond a quarter turn (cos theta < 0, G = I) the paper's |e_R| = sin(theta) falls back to
            # 0 at pi; keep its direction with the magnitude 2 - sin(theta) (g = mean G for G != I):
            # the paper's error up to pi/2, then growing to 2 at the half turn
            n = math.sqrt(float(self.e_R @ self.e_R))
            g = float(np.mean(G))
            if n > MONOTONIC_FLOOR:
                self.e_R = self.e_R * ((2.0 * g - n) / n)
        self.Omega_d_body = wq
        self.e_Omega = Omega - wq                                         # so3.e_Omega
        o0, o1, o2 = Omega[0], Omega[1], Omega[2]
        cr = np.array([o1 * wq[2] - o2 * wq[1], o2 * wq[0] - o0 * wq[2], o0 * wq[1] - o1 * wq[0]])
        self.alpha_d = Q @ Omega_d_dot - cr                               # so3.alpha_d
        self.e_A = self.e_Omega + c * self.e_R                            # so3.e_A
        self.psi = 0.5 * float(G @ (1.0 - np.diagonal(M)))                # so3.psi


class Tau1:
    """PD on SO(3): tau = -k_R e_R - k_Omega e_Omega."""

    name = 'tau1'

    def __init__(self, gains: AttitudeGains):
        self.gains = gains
        self._G = np.asarray(gains.G, dtype=float)
        self._k_ff = np.asarray(gains.k_ff, dtype=float)
        self._k_ffa = np.asarray(gains.k_ffa, dtype=float)
        self._ff = bool(np.any(self._k_ff) or np.any(self._k_ffa))
        self._ff_state = None
        w = 2.0 * math.pi * np.asarray(gains.ff_cutoff_hz, dtype=float)
        self._ff_w = w if np.any(w > 0.0) else None
        self._lag = LagCompensator(gains.lag_zero_hz, gains.lag_pole_hz) if any(
            z > 0.0 and p > 0.0 for z, p in zip(gains.lag_zero_hz, gains.lag_pole_hz)) else None
        self.last_errors: AttitudeErrors | None = None

    def reset(self) -> None:
        self.last_errors = None
        self._ff_state = None
        if self._lag is not None:
            self._lag.reset()

    def errors(self, R, Omega, R_d, Omega_d, Omega_d_dot) -> AttitudeErrors:
        err = AttitudeErrors(R, Omega, R_d, Omega_d, Omega_d_dot, self._G, self.gains.c, self.gains.error_form)
        self.last_errors = err
        return err

    def pd(self, err: AttitudeErrors) -> np.ndarray:
        """-k_R e_R - k_Omega e_Omega."""
        return -self.gains.k_R * err.e_R - self.gains.k_Omega * err.e_Omega

    def feedforward(self, err: AttitudeErrors, dt_s: float):
        """k_ff * Omega_d,body + k_ffa * alpha_d, each axis low-passed at its ff_cutoff_hz (exact first-order
        step over dt_s) where that is set; None with zero gains (the paper's laws)."""
        if not self._ff:
            return None
        ff = self._k_ff * err.Omega_d_body + self._k_ffa * err.alpha_d
        if self._ff_w is not None:
            if self._ff_state is None:
                self._ff_state = ff
            else:
                a = np.where(self._ff_w > 0.0, 1.0 - np.exp(-self._ff_w * max(dt_s, 0.0)), 1.0)
                self._ff_state = self._ff_state + a * (ff - self._ff_state)
            ff = self._ff_state
        return ff

    def output(self, feedback: np.ndarray, err: AttitudeErrors, dt_s: float) -> np.ndarray:
        """The law's feedback torque through the per-axis lag compensator (when set), plus the feed-forward."""
        tau = self._lag.step(feedback, dt_s) if self._lag is not None else feedback
        ff = self.feedforward(err, dt_s)
        return tau if ff is None else tau + ff

    def torque(self, R, Omega, R_d, Omega_d, Omega_d_dot, dt_s: float) -> np.ndarray:
        """Torque (N m, body) for this control step; dt_s (s) is the time since the last step."""
        err = self.errors(R, Omega, R_d, Omega_d, Omega_d_dot)
        return self.output(self.pd(err), err, dt_s)

    def robust_term(self, e_A: np.ndarray) -> np.ndarray:
        """-delta_b^2 e_A / (delta_b |e_A| + eps), shared by tau2 (v1) and tau3 (v2)."""
        db = self.gains.delta_b
        return -(db * db) * e_A / (db * math.sqrt(float(e_A @ e_A)) + self.gains.eps)


class Tau2(Tau1):
    """Robust adaptive: tau1 + v1 + Omega x Jbar Omega + Jbar alpha_d with the Jbar adaptation law,
    Jbar kept symmetric with eigenvalues in [J_min, J_max] (see the module docstring)."""

    name = 'tau2'

    def __init__(self, gains: AttitudeGains):
        super().__init__(gains)
        self.Jbar = gains.J0 * np.eye(3)

    def reset(self) -> None:
        super().reset()
        self.Jbar = self.gains.J0 * np.eye(3)

    def torque(self, R, Omega, R_d, Omega_d, Omega_d_dot, dt_s: float) -> np.ndarray:
        err = self.errors(R, Omega, R_d, Omega_d, Omega_d_dot)
        J = self.Jbar
        JO = J @ Omega
        gyro = np.array([Omega[1] * JO[2] - Omega[2] * JO[1], Omega[2] * JO[0] - Omega[0] * JO[2],
                         Omega[0] * JO[1] - Omega[1] * JO[0]])
        tau = self.output(self.pd(err) + self.robust_term(err.e_A) + gyro + J @ err.alpha_d, err, dt_s)
        g = self.gains
        if dt_s > 0.0 and g.k_J != 0.0:
            eA, ad = err.e_A, err.alpha_d
            H = so3.hat(eA)
            OO = np.outer(Omega, Omega)
            Jdot = 0.5 * g.k_J * (-np.outer(ad, eA) - np.outer(eA, ad) + OO @ H - H @ OO - 2.0 * g.sigma * J)
            J = J + dt_s * Jdot
            self.Jbar = project_inertia(0.5 * (J + J.T), g.J_min, g.J_max)
        return tau


def project_inertia(J: np.ndarray, J_min: float, J_max: float) -> np.ndarray:
    """Symmetric J (kg m^2) with its eigenvalues clipped to [J_min, J_max]: the nearest matrix (Frobenius
    norm) with J_min I <= J <= J_max I. J itself when it is already inside."""
    w, V = np.linalg.eigh(J)
    if w[0] >= J_min and w[-1] <= J_max:
        return J
    w = np.clip(w, J_min, J_max)
    return (V * w) @ V.T


class Tau3(Tau1):
    """Robust sliding mode (the proposed law): tau1 + v2."""

    name = 'tau3'

    def torque(self, R, Omega, R_d, Omega_d, Omega_d_dot, dt_s: float) -> np.ndarray:
        err = self.errors(R, Omega, R_d, Omega_d, Omega_d_dot)
        eA = err.e_A
        smc = -self.gains.k_v * smooth_power(eA, self.gains.rho_v, self.gains.phi_v)
        return self.output(self.pd(err) + smc + self.robust_term(eA), err, dt_s)


ATTITUDE_CONTROLLERS = {'tau1': Tau1, 'tau2': Tau2, 'tau3': Tau3}


def make_attitude_controller(name: str, gains: AttitudeGains) -> Tau1:
    """The attitude controller called `name` ('tau1', 'tau2' or 'tau3')."""
    try:
        cls = ATTITUDE_CONTROLLERS[name]
    except KeyError:
        raise ValueError(f'unknown attitude controller {name!r}: choose one of {sorted(ATTITUDE_CONTROLLERS)}') from None
    return cls(gains)
