"""Sensors: a mocap-like pose and an IMU, each with its own rate, latency and seeded noise.

Both sample the true state at multiples of their period (stamp = the sampling time, ns) and hand
the sample out `latency` later (rounded to physics steps), as a real receiver would. Noise is on
unless the scenario turns it off; every sensor draws from its own numpy Generator spawned from the
scenario seed, so a seed fixes every sample. Ground truth is kept apart (Simulator.true_state).

Mocap (world ENU): position + N(0, position_noise_m^2) per axis; orientation R_meas = R exp(hat(n)),
n ~ N(0, attitude_noise_rad^2) per axis (body-frame small rotation).
IMU (body frame FLU, at the robot's imu_site): gyro = omega_body + b_g + N(0, gyro_noise^2);
accelerometer = specific force R^T (a - g) + b_a + N(0, accel_noise^2); orientation like the mocap's
with orientation_noise_rad. Biases b start at N(0, bias_sigma^2) and random-walk with
bias_walk * sqrt(dt) per sample (units per sqrt(s)).
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

from flap_msgs_py.config import Field

MOCAP_SCHEMA = {
    'rate': Field(float, unit='Hz', range=(0.1, 100000.0)),
    'latency': Field(float, unit='s', range=(0.0, 1.0)),
    'position_noise': Field(float, unit='m', range=(0.0, 1.0)),
    'attitude_noise': Field(float, unit='rad', range=(0.0, 1.0)),
}
IMU_SCHEMA = {
    'rate': Field(float, unit='Hz', range=(0.1, 100000.0)),
    'latency': Field(float, unit='s', range=(0.0, 1.0)),
    'gyro_noise': Field(float, unit='rad/s', range=(0.0, 100.0)),
    'gyro_bias_sigma': Field(float, unit='rad/s', range=(0.0, 100.0)),
    'gyro_bias_walk': Field(float, unit=None, range=(0.0, 100.0), doc='rad/s per sqrt(s)'),
    'accel_noise': Field(float, unit='m/s^2', range=(0.0, 1000.0)),
    'accel_bias_sigma': Field(float, unit='m/s^2', range=(0.0, 1000.0)),
    'accel_bias_walk': Field(float, unit=None, range=(0.0, 1000.0), doc='m/s^2 per sqrt(s)'),
    'orientation_noise': Field(float, unit='rad', range=(0.0, 1.0)),
}


def perturbed_quat_xyzw(q_wxyz, n0: float, n1: float, n2: float) -> np.ndarray:
    """q (MuJoCo order w, x, y, z) times exp(n/2) (a body-frame rotation by the rotation vector n,
    rad): R_meas = R exp(hat(n)). Returns (x, y, z, w) with w >= 0."""
    w, x, y, z = float(q_wxyz[0]), float(q_wxyz[1]), float(q_wxyz[2]), float(q_wxyz[3])
    th = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    if th > 1e-15:
        c, sk = math.cos(0.5 * th), math.sin(0.5 * th) / th
        bw, bx, by, bz = c, sk * n0, sk * n1, sk * n2
        w, x, y, z = (w * bw - x * bx - y * by - z * bz, w * bx + x * bw + y * bz - z * by,
                      w * by - x * bz + y * bw + z * bx, w * bz + x * by - y * bx + z * bw)
    nrm = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        nrm = -nrm
    return np.array([x / nrm, y / nrm, z / nrm, w / nrm])


class _PeriodicSensor:
    """Sampling schedule in integer steps: sample when step % period_steps == 0, deliver latency later."""

    def __init__(self, rate_hz: float, latency_s: float, dt_s: float):
        self.period_steps = max(1, int(round(1.0 / (rate_hz * dt_s))))
        self.latency_steps = int(round(latency_s / dt_s))
        self.dt_ns = int(round(dt_s * 1e9))
        self.dt_s = dt_s
        self._queue: deque = deque()

    def due_sample(self, step: int) -> bool:
        return step % self.period_steps == 0

    def push(self, step: int, sample) -> None:
        self._queue.append((step + self.latency_steps, sample))

    def pop_ready(self, step: int) -> list:
        """Samples whose delivery step has come (oldest first)."""
        out = []
        q = self._queue
        while q and q[0][0] <= step:
            out.append(q.popleft()[1])
        return out

    @property
    def rate_hz(self) -> float:
        return 1.0 / (self.period_steps * self.dt_s)


class MocapSensor(_PeriodicSensor):
    """Pose samples (stamp_ns, position_m (3,), q_xyzw (4,)) in world ENU."""

    def __init__(self, cfg: dict, dt_s: float, rng: np.random.Generator, noise: bool = True):
        super().__init__(cfg['rate'], cfg['latency'], dt_s)
        self.sigma_p = cfg['position_noise'] if noise else 0.0
        self.sigma_att = cfg['attitude_noise'] if noise else 0.0
        self.rng = rng

    def sample(self, step: int, p: np.ndarray, q_wxyz: np.ndarray) -> None:
        """Sample the true pose (p world m, q_wxyz world-from-body, MuJoCo order) at `step`."""
        p = np.array(p, dtype=float)
        if self.sigma_p > 0.0:
            p += self.rng.normal(0.0, self.sigma_p, 3)
        if self.sigma_att > 0.0:
            n = self.rng.normal(0.0, self.sigma_att, 3)
            q = perturbed_quat_xyzw(q_wxyz, n[0], n[1], n[2])
        else:
            q = perturbed_quat_xyzw(q_wxyz, 0.0, 0.0, 0.0)
        self.push(step, (step * self.dt_ns, p, q))


class ImuSensor(_PeriodicSensor):
    """IMU samples (stamp_ns, gyro_rad_s (3,), accel_m_s2 (3,), q_xyzw (4,)), body frame."""

    def __init__(self, cfg: dict, dt_s: float, rng: np.random.Generator, noise: bool = True):
        super().__init__(cfg['rate'], cfg['latency'], dt_s)
        k = 1.0 if noise else 0.0
        self.sg, self.sa, self.so = k * cfg['gyro_noise'], k * cfg['accel_noise'], k * cfg['orientation_noise']
        self.walk_g = k * cfg['gyro_bias_walk'] * math.sqrt(self.period_steps * dt_s)
        self.walk_a = k * cfg['accel_bias_walk'] * math.sqrt(self.period_steps * dt_s)
        self.rng = rng
        self.gyro_bias = rng.normal(0.0, cfg['gyro_bias_sigma'], 3) * k
        self.accel_bias = rng.normal(0.0, cfg['accel_bias_sigma'], 3) * k
        self.noise = noise

    def sample(self, step: int, q_wxyz: np.ndarray, omega_body: np.ndarray, specific_force_body: np.ndarray) -> None:
        """Sample at `step` from q_wxyz (world-from-body, MuJoCo order), body rates (rad/s) and
        specific force (m/s^2, body)."""
        if self.noise:
            # (omega + bias) + sg n per axis, in Python floats (the same IEEE operations as numpy's)
            n0, n1, n2, n3, n4, n5, n6, n7, n8 = self.rng.standard_normal(9).tolist()
            g0, g1, g2 = omega_body.tolist()
            b0, b1, b2 = self.gyro_bias.tolist()
            a0, a1, a2 = specific_force_body.tolist()
            c0, c1, c2 = self.accel_bias.tolist()
            sg, sa, so = self.sg, self.sa, self.so
            gyro = np.array([(g0 + b0) + sg * n0, (g1 + b1) + sg * n1, (g2 + b2) + sg * n2])
            acc = np.array([(a0 + c0) + sa * n3, (a1 + c1) + sa * n4, (a2 + c2) + sa * n5])
            q = perturbed_quat_xyzw(q_wxyz, so * n6, so * n7, so * n8)
            if self.walk_g > 0.0 or self.walk_a > 0.0:
                w0, w1, w2, w3, w4, w5 = self.rng.standard_normal(6).tolist()
                kg, ka = self.walk_g, self.walk_a
                self.gyro_bias = np.array([b0 + kg * w0, b1 + kg * w1, b2 + kg * w2])
                self.accel_bias = np.array([c0 + ka * w3, c1 + ka * w4, c2 + ka * w5])
        else:
            gyro = omega_body + self.gyro_bias
            acc = specific_force_body + self.accel_bias
            q = perturbed_quat_xyzw(q_wxyz, 0.0, 0.0, 0.0)
        self.push(step, (step * self.dt_ns, gyro, acc, q))
