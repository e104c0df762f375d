"""Mocap frames -> pose and body angular velocity (pure numpy; no ROS).

`PoseProcessor.update(t_ns, p_m, R)` takes one mocap frame (source stamp t_ns, position in world m,
rotation R body->world, either may be NaN when the body is untracked) and returns a `MocapSample`:
the pose, the body angular velocity omega (rad/s, body frame) from successive rotations,

    omega_body = log(R_prev^T R) / dt,   dt from the source stamps (not arrival times),

low-pass filtered with flap_control.rate_filter.RateFilter (the exact-discretised second-order filter
of docs/model.md 4.1, here with the bridge's own, wider w_n and zeta from config/bridge.yaml: it only
tames finite-difference noise; the controllers' filter_node applies docs/model.md's 8 Hz filter after),
and dropout detection: an untracked frame, or a stamp gap over dropout_s, is a dropout; the rate is
not differenced across it (the filter restarts at the next valid pair). No acceleration is estimated
(the IMU message marks linear acceleration as not measured).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flap_msgs_py.so3 import orthonormalize
from flap_control.rate_filter import RateFilter


def so3_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, rad) of a rotation matrix; robust near 0 and pi."""
    R = np.asarray(R, dtype=float)
    c = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        return 0.5 * w
    if math.pi - angle < 1e-4:
        # near pi: axis from the diagonal of (R + I) / 2 = a a^T
        B = (R + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(B)))
        a = B[:, i] / math.sqrt(max(B[i, i], 1e-12))
        if np.dot(a, w) < 0:
            a = -a
        return a * angle
    return w * (angle / (2.0 * math.sin(angle)))


@dataclass
class MocapSample:
    """One processed frame. valid: finite pose; omega_body (rad/s) is None until two valid frames."""

    t_ns: int
    valid: bool
    position_m: np.ndarray
    R: np.ndarray
    omega_body: tuple[float, float, float] | None
    dropout: bool


class PoseProcessor:
    """Mocap frames -> MocapSample (pose, filtered body rate, dropouts). See the module docstring."""

    def __init__(self, dropout_s: float, rate_filter_w_n: float, rate_filter_zeta: float):
        self.dropout_s = float(dropout_s)
        self.filter = RateFilter(rate_filter_w_n, rate_filter_zeta, max_gap_s=dropout_s)
        self._prev: tuple[int, np.ndarray] | None = None
        self.frames = 0
        self.invalid_frames = 0
        self.dropouts = 0
        self.in_dropout = False

    def update(self, t_ns: int, position_m, R) -> MocapSample:
        self.frames += 1
        p = np.asarray(position_m, dtype=float).reshape(3)
        R = np.asarray(R, dtype=float).reshape(3, 3)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R))):
            self.invalid_frames += 1
            if not self.in_dropout:
                self.dropouts += 1
            self.in_dropout = True
            self._prev = None
            return MocapSample(t_ns, False, p, R, None, True)
        R = orthonormalize(R)
        dropout = False
        omega = None
        if self._prev is not None:
            t_prev, R_prev = self._prev
            dt_s = (t_ns - t_prev) * 1e-9
            if dt_s <= 0:
                return MocapSample(t_ns, True, p, R, self.filter.output, False)  # duplicate stamp
            if dt_s > self.dropout_s:
                dropout = True
                self.dropouts += 1
                self.filter.reset()
            else:
                raw = so3_log(R_prev.T @ R) / dt_s
                omega = self.filter.update(t_ns, float(raw[0]), float(raw[1]), float(raw[2]))
        self.in_dropout = False
        self._prev = (t_ns, R)
        return MocapSample(t_ns, True, p, R, omega, dropout)
