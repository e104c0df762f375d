"""Encoding of flap_control's data in standard ROS 2 messages (the contract's types).

- Setpoints (/flap/setpoint/position, /flap/setpoint/attitude): trajectory_msgs/MultiDOFJointTrajectory
  with one joint (the body frame) and one point: transforms[0] = (p_d m, R_d as quaternion),
  velocities[0] = (linear v_d m/s world, angular Omega_d rad/s body), accelerations[0] =
  (linear v_d_dot m/s^2 world, angular Omega_d_dot rad/s^2 body). header.stamp = the control tick;
  points[0].time_from_start = how much older than the tick the newest pose the tick acts on is
  (downstream units wait for odometry/pose at least that new: deterministic under lockstep).
- Odometry (/flap/odom): nav_msgs/Odometry, pose in world, twist.linear = ESO velocity in WORLD
  (child_frame_id = world says so), orientation passed through from the pose.
- Vector3Stamped for disturbance z (N, world), thrust u_t (m/s^2, world) and torque tau (N m, body).
Message classes are imported once at module level (message packages, no rclpy node needed).
"""
from __future__ import annotations

import math

import numpy as np

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from flap_msgs_py.contract import FRAME_BODY, FRAME_WORLD
from flap_msgs_py.conversions import NS_PER_S, ns_to_stamp, quat_to_rot, rot_to_quat, stamp_to_ns


def stamp_ns(header) -> int:
    """A message header's stamp in integer nanoseconds."""
    return stamp_to_ns(header.stamp)


def finite(*values) -> bool:
    for v in values:
        if not math.isfinite(v):
            return False
    return True


# Setpoints built in this process remember their numbers, so an in-process consumer (the embedded
# ControlStack) skips decoding them again; a message from DDS is a new object and is decoded.
_PARSED: dict = {}
_PARSED_MAX = 64


def setpoint_msg(t_ns: int, p, R, v, w, a, wd, data_ns: int | None = None):
    """MultiDOFJointTrajectory setpoint (see module docstring). data_ns: stamp of the newest pose the
    tick acts on (carried as points[0].time_from_start = t_ns - data_ns; default t_ns)."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = FRAME_WORLD
    msg.joint_names = [FRAME_BODY]
    q = rot_to_quat(R)
    pt = MultiDOFJointTrajectoryPoint()
    # data_ns < 0: no pose yet; the age then reaches back before t = 0 so no input can be waited for
    age = 0 if data_ns is None else (int(t_ns) + 1 if data_ns < 0 else max(0, int(t_ns) - int(data_ns)))
    pt.time_from_start.sec, pt.time_from_start.nanosec = age // NS_PER_S, age % NS_PER_S
    pt.transforms = [Transform(translation=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                               rotation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])))]
    pt.velocities = [Twist(linear=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
                           angular=Vector3(x=float(w[0]), y=float(w[1]), z=float(w[2])))]
    pt.accelerations = [Twist(linear=Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2])),
                              angular=Vector3(x=float(wd[0]), y=float(wd[1]), z=float(wd[2])))]
    msg.points = [pt]
    vals = np.array([p[0], p[1], p[2], v[0], v[1], v[2], w[0], w[1], w[2], a[0], a[1], a[2], wd[0], wd[1], wd[2]],
                    dtype=float)
    if np.all(np.isfinite(vals)) and np.all(np.isfinite(R)):
        if len(_PARSED) >= _PARSED_MAX:
            _PARSED.clear()
        _PARSED[id(msg)] = (msg, (int(t_ns), vals[0:3], quat_to_rot(q), vals[3:6], vals[6:9], vals[9:12], vals[12:15],
                                  int(t_ns) - age))
    return msg


def parse_setpoint(msg):
    """MultiDOFJointTrajectory -> (t_ns, p, R, v, w, a, wd, data_ns); ValueError if malformed/NaN."""
    hit = _PARSED.get(id(msg))
    if hit is not None and hit[0] is msg:
        return hit[1]
    if not msg.points or not msg.points[0].transforms:
        raise ValueError('setpoint has no point/transform')
    pt = msg.points[0]
    tr = pt.transforms[0]
    p = np.array([tr.translation.x, tr.translation.y, tr.translation.z])
    q = (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w)
    zero = np.zeros(3)
    if pt.velocities:
        t = pt.velocities[0]
        v, w = np.array([t.linear.x, t.linear.y, t.linear.z]), np.array([t.angular.x, t.angular.y, t.angular.z])
    else:
        v, w = zero, zero
    if pt.accelerations:
        t = pt.accelerations[0]
        a, wd = np.array([t.linear.x, t.linear.y, t.linear.z]), np.array([t.angular.x, t.angular.y, t.angular.z])
    else:
        a, wd = zero, zero
    if not (np.all(np.isfinite(p)) and finite(*q) and np.all(np.isfinite(v)) and np.all(np.isfinite(w))
            and np.all(np.isfinite(a)) and np.all(np.isfinite(wd))):
        raise ValueError('setpoint holds a non-finite value')
    t = stamp_ns(msg.header)
    d = pt.time_from_start
    return t, p, quat_to_rot(q), v, w, a, wd, t - stamp_to_ns(d)


def vector3_stamped(t_ns: int, frame_id: str, v):
    msg = Vector3Stamped()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = frame_id
    vec = msg.vector
    vec.x, vec.y, vec.z = float(v[0]), float(v[1]), float(v[2])
    return msg


def odometry(t_ns: int, p, v, q_xyzw):
    """nav_msgs/Odometry with ESO position p (m) and velocity v (m/s), both world; orientation passed through."""
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = FRAME_WORLD
    msg.child_frame_id = FRAME_WORLD        # twist expressed in world
    pp = msg.pose.pose.position
    pp.x, pp.y, pp.z = float(p[0]), float(p[1]), float(p[2])
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = (float(x) for x in q_xyzw)
    tl = msg.twist.twist.linear
    tl.x, tl.y, tl.z = float(v[0]), float(v[1]), float(v[2])
    return msg


class Command:
    """An actuator command inside the control process: stamp (ns) and {joint name: value}.

    Units return these on /flap/actuators/command; a node publishes each as a JointState
    (to_msg), the embedded stack merges those of one tick by name into one JointState."""

    __slots__ = ('t_ns', 'values')

    def __init__(self, t_ns: int, values: dict):
        self.t_ns, self.values = int(t_ns), values

    def to_msg(self):
        return joint_command(self.t_ns, self.values)


def joint_command(t_ns: int, values: dict):
    msg = JointState()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.name = list(values)
    msg.position = [float(x) for x in values.values()]
    return msg


def status_msg(t_ns: int, node: str, level: int, message: str, values: dict | None = None):
    """diagnostic_msgs/DiagnosticArray with one status (level 0 OK, 1 WARN, 2 ERROR)."""
    msg = DiagnosticArray()
    msg.header.stamp = ns_to_stamp(t_ns)
    st = DiagnosticStatus(level=bytes([level]), name=f'flap_control/{node}', message=message, hardware_id='')
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in (values or {}).items()]
    msg.status = [st]
    return msg
