"""The typed records the control units exchange (no rclpy): one per kind of data on the contract's topics.

Stamps are integer nanoseconds of the stream's clock (sim time or the robot's). Frames: world ENU
(x east, y north, z up, m), body FLU (x forward, y left, z up); quaternions are (x, y, z, w), body ->
world. flap_control.messages converts each record to and from its ROS 2 message at the edge (the
nodes, the embedded ControlStack); a record holds exactly what its message carries, so a unit
computes the same whether its input came over DDS or in-process.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from flap_msgs_py.conversions import quat_to_rot, rot_to_quat

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Cov9 = tuple[float, ...]
ZERO_COV: Cov9 = (0.0,) * 9


def finite(*values: float) -> bool:
    for v in values:
        if not math.isfinite(v):
            return False
    return True


class ImuSample(NamedTuple):
    """/flap/imu, /flap/imu/filtered: body FLU angular velocity (rad/s), specific force (m/s^2) and the
    IMU's orientation estimate (body -> world), with the message's covariances (row-major 3x3)."""
    t_ns: int
    frame_id: str
    orientation: Quat
    angular_velocity: Vec3
    linear_acceleration: Vec3
    orientation_covariance: Cov9 = ZERO_COV
    angular_velocity_covariance: Cov9 = ZERO_COV
    linear_acceleration_covariance: Cov9 = ZERO_COV


class PoseSample(NamedTuple):
    """/flap/pose: position (m, world ENU) and orientation (body -> world) of the body, stamped when measured."""
    t_ns: int
    frame_id: str
    position: Vec3
    orientation: Quat


class OdometrySample(NamedTuple):
    """/flap/odom: ESO position (m) and velocity (m/s), both world ENU; orientation passed through."""
    t_ns: int
    position: Vec3
    velocity: Vec3
    orientation: Quat


class StampedVector(NamedTuple):
    """A stamped 3-vector in frame_id: thrust u_t (m/s^2, world), disturbance z (N, world), torque tau (N m, body)."""
    t_ns: int
    frame_id: str
    vector: Vec3


class ActuatorCommand(NamedTuple):
    """/flap/actuators/command: {joint name: value} (rad for biases and rudder, Hz for flap_frequency).
    The nodes publish each as a JointState; the embedded stack merges those of one tick by name."""
    t_ns: int
    values: dict


class HealthStatus(NamedTuple):
    """/flap/control/status: a change of a unit's health (level 0 OK, 1 WARN, 2 ERROR); values: the
    status's key/value pairs (e.g. ('dropped', '3'): inputs dropped so far), empty when there are none."""
    t_ns: int
    node: str
    level: int
    message: str
    values: tuple = ()


class Setpoint(NamedTuple):
    """/flap/setpoint/position and /flap/setpoint/attitude: the control tick t_ns and its references.

    p_d (m, world), v_d (m/s, world), a_d = v_d_dot (m/s^2, world); the attitude R_d (body -> world)
    with q_d its unit quaternion, Omega_d (rad/s, body of R_d), Omega_d_dot (rad/s^2). data_ns: the
    stamp of the newest pose the tick acts on (downstream units wait for inputs at least that new);
    -1 when the tick names no pose. Build one with Setpoint.build: the attitude travels as a
    quaternion (as in the message), so R_d is quat_to_rot(q_d) whether it came over DDS or in-process.
    """
    t_ns: int
    p_d: np.ndarray
    q_d: Quat
    R_d: np.ndarray
    v_d: np.ndarray
    Omega_d: np.ndarray
    a_d: np.ndarray
    Omega_d_dot: np.ndarray
    data_ns: int

    @classmethod
    def build(cls, t_ns: int, p, R, v, w, a, wd, data_ns: int | None = None) -> 'Setpoint':
        """From any 3-sequences and a rotation matrix R; data_ns None: the tick's own stamp (a pose
        newer than the tick is named as the tick)."""
        t_ns = int(t_ns)
        d = t_ns if data_ns is None else (-1 if data_ns < 0 else min(int(data_ns), t_ns))
        q = rot_to_quat(R)
        q = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
        return cls(t_ns, _vec(p), q, _rot(q), _vec(v), _vec(w), _vec(a), _vec(wd), d)

    @classmethod
    def from_quaternion(cls, t_ns: int, p, q, v, w, a, wd, data_ns: int) -> 'Setpoint':
        """As carried by the message; ValueError for a finite quaternion of zero norm."""
        q = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
        return cls(int(t_ns), _vec(p), q, _rot(q), _vec(v), _vec(w), _vec(a), _vec(wd), int(data_ns))


def _rot(q: Quat) -> np.ndarray:
    """R of a finite quaternion; NaN for a non-finite one (messages.from_msg then rejects the setpoint)."""
    return quat_to_rot(q) if finite(*q) else np.full((3, 3), math.nan)


def _vec(x) -> np.ndarray:
    return np.array([float(x[0]), float(x[1]), float(x[2])])
