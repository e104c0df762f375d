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

This module is the edge between the units (flap_control.records) and ROS 2: X_from_msg / X_to_msg per
record, and from_msg(topic, msg, limits) / to_msg(record) through the DECODERS / ENCODERS tables that
the nodes (nodes/unit_node.py) and the embedded ControlStack use. from_msg is where inputs are checked:
a message with a non-finite value or one beyond config/control.yaml's input_limits
(flap_control.limits) is rejected, so no unit ever computes with it.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from flap_msgs_py import contract as C
from flap_msgs_py.contract import FRAME_BODY, FRAME_WORLD
from flap_msgs_py.conversions import NS_PER_S, ns_to_stamp, stamp_to_ns

from .records import (ActuatorCommand, HealthStatus, ImuSample, OdometrySample, PoseSample, Setpoint,
                      StampedVector)


def stamp_ns(header) -> int:
    """A message header's stamp in integer nanoseconds."""
    return stamp_to_ns(header.stamp)


def setpoint_to_msg(sp: Setpoint):
    """MultiDOFJointTrajectory of a Setpoint (see module docstring)."""
    t_ns = sp.t_ns
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = FRAME_WORLD
    msg.joint_names = [FRAME_BODY]
    p, q, v, w, a, wd = sp.p_d, sp.q_d, sp.v_d, sp.Omega_d, sp.a_d, sp.Omega_d_dot
    pt = MultiDOFJointTrajectoryPoint()
    # data_ns < 0: no pose yet; the age then reaches back before t = 0 so no input can be waited for
    age = t_ns + 1 if sp.data_ns < 0 else t_ns - sp.data_ns
    pt.time_from_start.sec, pt.time_from_start.nanosec = age // NS_PER_S, age % NS_PER_S
    pt.transforms = [Transform(translation=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                               rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))]
    pt.velocities = [Twist(linear=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
                           angular=Vector3(x=float(w[0]), y=float(w[1]), z=float(w[2])))]
    pt.accelerations = [Twist(linear=Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2])),
                              angular=Vector3(x=float(wd[0]), y=float(wd[1]), z=float(wd[2])))]
    msg.points = [pt]
    return msg


def setpoint_msg(t_ns: int, p, R, v, w, a, wd, data_ns: int | None = None):
    """The message of Setpoint.build(t_ns, p, R, v, w, a, wd, data_ns) (tests, synthetic bags)."""
    return setpoint_to_msg(Setpoint.build(t_ns, p, R, v, w, a, wd, data_ns))


def setpoint_from_msg(msg) -> Setpoint:
    """MultiDOFJointTrajectory -> Setpoint (non-finite values are kept: from_msg rejects them);
    ValueError when it has no point/transform or a zero quaternion."""
    if not msg.points or not msg.points[0].transforms:
        raise ValueError('setpoint has no point/transform')
    pt = msg.points[0]
    tr = pt.transforms[0]
    p = (tr.translation.x, tr.translation.y, tr.translation.z)
    q = (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w)
    zero = (0.0, 0.0, 0.0)
    if pt.velocities:
        t = pt.velocities[0]
        v, w = (t.linear.x, t.linear.y, t.linear.z), (t.angular.x, t.angular.y, t.angular.z)
    else:
        v, w = zero, zero
    if pt.accelerations:
        t = pt.accelerations[0]
        a, wd = (t.linear.x, t.linear.y, t.linear.z), (t.angular.x, t.angular.y, t.angular.z)
    else:
        a, wd = zero, zero
    t = stamp_ns(msg.header)
    d = pt.time_from_start
    return Setpoint.from_quaternion(t, p, q, v, w, a, wd, t - stamp_to_ns(d))


# ---------------------------------------------------------------- sensors in
def imu_from_msg(msg) -> ImuSample:
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return ImuSample(stamp_ns(msg.header), msg.header.frame_id, (o.x, o.y, o.z, o.w), (w.x, w.y, w.z),
                     (a.x, a.y, a.z), tuple(msg.orientation_covariance), tuple(msg.angular_velocity_covariance),
                     tuple(msg.linear_acceleration_covariance))


def imu_to_msg(s: ImuSample):
    msg = Imu()
    msg.header.stamp = ns_to_stamp(s.t_ns)
    msg.header.frame_id = s.frame_id
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    o.x, o.y, o.z, o.w = s.orientation
    w.x, w.y, w.z = s.angular_velocity
    a.x, a.y, a.z = s.linear_acceleration
    msg.orientation_covariance = s.orientation_covariance
    msg.angular_velocity_covariance = s.angular_velocity_covariance
    msg.linear_acceleration_covariance = s.linear_acceleration_covariance
    return msg


def pose_from_msg(msg) -> PoseSample:
    pp, q = msg.pose.position, msg.pose.orientation
    return PoseSample(stamp_ns(msg.header), msg.header.frame_id, (pp.x, pp.y, pp.z), (q.x, q.y, q.z, q.w))


def odometry_from_msg(msg) -> OdometrySample:
    pp, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    return OdometrySample(stamp_ns(msg.header), (pp.x, pp.y, pp.z), (v.x, v.y, v.z), (q.x, q.y, q.z, q.w))


def odometry_to_msg(s: OdometrySample):
    return odometry(s.t_ns, s.position, s.velocity, s.orientation)


def vector_from_msg(msg) -> StampedVector:
    v = msg.vector
    return StampedVector(stamp_ns(msg.header), msg.header.frame_id, (v.x, v.y, v.z))


def vector_to_msg(s: StampedVector):
    return vector3_stamped(s.t_ns, s.frame_id, s.vector)


def clock_ns(msg) -> int:
    """rosgraph_msgs/Clock -> its time in ns (the reference node's tick trigger under sim time)."""
    return stamp_to_ns(msg.clock)


def command_to_msg(c: ActuatorCommand):
    return joint_command(c.t_ns, c.values)


def status_to_msg(s: HealthStatus):
    return status_msg(s.t_ns, s.node, s.level, s.message, dict(s.values))


def vector3_stamped(t_ns: int, frame_id: str, v):
    msg = Vector3Stamped()
    st = msg.header.stamp
    st.sec, st.nanosec = int(t_ns) // NS_PER_S, int(t_ns) % NS_PER_S
    msg.header.frame_id = frame_id
    vec = msg.vector
    vec.x, vec.y, vec.z = float(v[0]), float(v[1]), float(v[2])
    return msg


def odometry(t_ns: int, p, v, q_xyzw):
    """nav_msgs/Odometry with ESO position p (m) and velocity v (m/s), both world; orientation passed through."""
    msg = Odometry()
    st = msg.header.stamp
    st.sec, st.nanosec = int(t_ns) // NS_PER_S, int(t_ns) % NS_PER_S
    msg.header.frame_id = FRAME_WORLD
    msg.child_frame_id = FRAME_WORLD        # twist expressed in world
    pp = msg.pose.pose.position
    pp.x, pp.y, pp.z = float(p[0]), float(p[1]), float(p[2])
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = (float(x) for x in q_xyzw)
    tl = msg.twist.twist.linear
    tl.x, tl.y, tl.z = float(v[0]), float(v[1]), float(v[2])
    return msg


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


# ---------------------------------------------------------------- the edge's tables
# {topic: message -> record} for every topic a unit subscribes to, {record type: record -> message}
# for what units publish (a topic's record type is fixed by the contract's message type).
DECODERS = {
    C.IMU.name: imu_from_msg, C.IMU_FILTERED.name: imu_from_msg, C.POSE.name: pose_from_msg,
    C.ODOM.name: odometry_from_msg, C.ESO_DISTURBANCE.name: vector_from_msg,
    C.THRUST_COMMAND.name: vector_from_msg, C.SETPOINT_POSITION.name: setpoint_from_msg,
    C.SETPOINT_ATTITUDE.name: setpoint_from_msg, C.CLOCK.name: clock_ns,
}
ENCODERS = {
    ImuSample: imu_to_msg, OdometrySample: odometry_to_msg, StampedVector: vector_to_msg,
    Setpoint: setpoint_to_msg, ActuatorCommand: command_to_msg, HealthStatus: status_to_msg,
}


def to_msg(record):
    """The ROS 2 message of a record (ENCODERS)."""
    return ENCODERS[type(record)](record)


def from_msg(topic: str, msg, limits):
    """The record of a message on topic (DECODERS); ValueError, with the reason, when it cannot be
    one or is no measurement (limits: flap_control.limits.InputLimits, limits.check)."""
    rec = DECODERS[topic](msg)
    why = limits.check(topic, rec)
    if why is not None:
        raise ValueError(why)
    return rec
