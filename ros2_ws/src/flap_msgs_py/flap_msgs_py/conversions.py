"""Conversions between numpy and standard ROS 2 messages, and between stamps and seconds.

Conventions: quaternions as numpy arrays are (x, y, z, w) like geometry_msgs/Quaternion; rotation
matrices R map body vectors to world (v_world = R @ v_body). Time in seconds (float) or integer
nanoseconds. Message classes are imported lazily so the pure-numpy functions need no ROS.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np

NS_PER_S = 1_000_000_000


# ---------------------------------------------------------------- rotations
def quat_to_rot(q_xyzw: Sequence[float]) -> np.ndarray:
    """Unit quaternion (x, y, z, w) -> 3x3 rotation matrix (normalises the input)."""
    x, y, z, w = (float(v) for v in q_xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > 0.0 or not math.isfinite(n):
        raise ValueError(f'quaternion {q_xyzw!r} has no finite non-zero norm')
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rot_to_quat(R: np.ndarray) -> np.ndarray:
    """3x3 rotation matrix -> unit quaternion (x, y, z, w) with w >= 0 (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def quat_wxyz_to_xyzw(q: Sequence[float]) -> np.ndarray:
    """MuJoCo order (w, x, y, z) -> ROS order (x, y, z, w)."""
    return np.array([q[1], q[2], q[3], q[0]], dtype=float)


def quat_xyzw_to_wxyz(q: Sequence[float]) -> np.ndarray:
    """ROS order (x, y, z, w) -> MuJoCo order (w, x, y, z)."""
    return np.array([q[3], q[0], q[1], q[2]], dtype=float)


def euler_zyx_from_rot(R: np.ndarray) -> np.ndarray:
    """Rotation matrix -> ZYX Euler angles (roll, pitch, yaw) in rad, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    R = np.asarray(R, dtype=float)
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def rot_from_euler_zyx(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """ZYX Euler angles (rad) -> rotation matrix R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


# ---------------------------------------------------------------- time
def seconds_to_ns(t_s: float) -> int:
    """Seconds -> integer nanoseconds (rounded)."""
    return int(round(float(t_s) * NS_PER_S))


def ns_to_seconds(t_ns: int) -> float:
    """Integer nanoseconds -> seconds."""
    return int(t_ns) / NS_PER_S


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time (or Duration: the same sec/nanosec fields) -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_to_seconds(stamp) -> float:
    """builtin_interfaces/Time -> seconds."""
    return stamp_to_ns(stamp) / NS_PER_S


def ns_to_stamp(t_ns: int):
    """Integer nanoseconds (>= 0) -> builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time
    t_ns = int(t_ns)
    if t_ns < 0:
        raise ValueError(f'stamp {t_ns} ns is negative: ROS time starts at 0')
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def seconds_to_stamp(t_s: float):
    """Seconds (>= 0) -> builtin_interfaces/Time."""
    return ns_to_stamp(seconds_to_ns(t_s))


# ---------------------------------------------------------------- vectors and poses
def vector3_to_np(v) -> np.ndarray:
    """geometry_msgs/Vector3 or Point -> (3,) array."""
    return np.array([v.x, v.y, v.z], dtype=float)


def np_to_vector3(a: Sequence[float]):
    """(3,) array -> geometry_msgs/Vector3."""
    from geometry_msgs.msg import Vector3
    return Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2]))


def np_to_point(a: Sequence[float]):
    """(3,) array -> geometry_msgs/Point."""
    from geometry_msgs.msg import Point
    return Point(x=float(a[0]), y=float(a[1]), z=float(a[2]))


def quaternion_msg_to_np(q) -> np.ndarray:
    """geometry_msgs/Quaternion -> (x, y, z, w) array."""
    return np.array([q.x, q.y, q.z, q.w], dtype=float)


def np_to_quaternion_msg(q_xyzw: Sequence[float]):
    """(x, y, z, w) array -> geometry_msgs/Quaternion."""
    from geometry_msgs.msg import Quaternion
    return Quaternion(x=float(q_xyzw[0]), y=float(q_xyzw[1]), z=float(q_xyzw[2]), w=float(q_xyzw[3]))


def rot_to_quaternion_msg(R: np.ndarray):
    """Rotation matrix -> geometry_msgs/Quaternion."""
    return np_to_quaternion_msg(rot_to_quat(R))


def quaternion_msg_to_rot(q) -> np.ndarray:
    """geometry_msgs/Quaternion -> rotation matrix."""
    return quat_to_rot(quaternion_msg_to_np(q))


def pose_msg_to_np(pose):
    """geometry_msgs/Pose -> (position (3,), R (3,3))."""
    return vector3_to_np(pose.position), quaternion_msg_to_rot(pose.orientation)


def make_pose_stamped(t_ns: int, frame_id: str, p: Sequence[float], R: np.ndarray):
    """geometry_msgs/PoseStamped from a stamp (ns), frame, position (m) and rotation matrix."""
    from geometry_msgs.msg import Pose, PoseStamped
    msg = PoseStamped()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = frame_id
    msg.pose = Pose(position=np_to_point(p), orientation=rot_to_quaternion_msg(R))
    return msg


def all_finite(*arrays) -> bool:
    """True when every value of every array-like is finite."""
    return all(bool(np.all(np.isfinite(np.asarray(a, dtype=float)))) for a in arrays)


# ---------------------------------------------------------------- JointState by name
def make_joint_state(t_ns: int, values: Mapping[str, float], velocities: Mapping[str, float] | None = None,
                     frame_id: str = ''):
    """sensor_msgs/JointState with name/position from a mapping (order kept), optional velocities."""
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = frame_id
    msg.name = [str(k) for k in values]
    msg.position = [float(v) for v in values.values()]
    if velocities is not None:
        msg.velocity = [float(velocities[k]) for k in values]
    return msg


def joint_state_to_dict(msg) -> dict:
    """sensor_msgs/JointState -> {name: position}. Raises ValueError on a name/position length mismatch."""
    names, pos = list(msg.name), list(msg.position)
    if len(names) != len(pos):
        raise ValueError(f'JointState has {len(names)} names but {len(pos)} positions')
    return dict(zip(names, (float(p) for p in pos)))


def merge_joint_values(current: Mapping[str, float], update: Mapping[str, float],
                       allowed: Iterable[str] | None = None):
    """Merge update into current by name. Returns (merged dict, rejected {name: reason}).

    Unknown names (not in allowed, when given) and non-finite values are rejected and the last good
    value is kept.
    """
    merged = dict(current)
    rejected = {}
    allowed_set = None if allowed is None else set(allowed)
    for name, value in update.items():
        if allowed_set is not None and name not in allowed_set:
            rejected[name] = f'unknown joint name {name!r}; expected one of {sorted(allowed_set)}'
            continue
        if not math.isfinite(float(value)):
            rejected[name] = f'non-finite value {value!r} for {name!r}; last good value kept'
            continue
        merged[name] = float(value)
    return merged, rejected
