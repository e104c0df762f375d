"""Real rclpy nodes over DDS (loopback): a node fed NaN, huge finite or stale inputs stays up, publishes
nothing non-finite and reports (reason and count of the dropped inputs).

Each test starts a control node as its own process (the console script of `make venv`), talks to it
from an rclpy node in the test process and stops it with SIGINT (process group, bounded wait).
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import make_pose_stamped, ns_to_stamp
from flap_msgs_py.env import local_dds_env

pytestmark = pytest.mark.ros


def _exe(name: str) -> str:
    p = Path(sys.prefix) / 'lib' / 'flap_control' / name
    if not p.exists():
        pytest.skip(f'{p} missing: run `make venv` (installs the console scripts)')
    return str(p)


class NodeProcess:
    def __init__(self, exe: str, params: dict | None = None):
        args = [_exe(exe), '--ros-args']
        for k, v in (params or {}).items():
            args += ['-p', f'{k}:={v}']
        self.proc = subprocess.Popen(args, env=local_dds_env(), start_new_session=True,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def stop(self) -> str:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        return self.proc.stdout.read()


@pytest.fixture
def ros_node():
    rclpy.init()
    node = rclpy.create_node('control_nan_test')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _spin_until(node, cond, timeout_s: float):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end and not cond():
        rclpy.spin_once(node, timeout_sec=0.01)
    return cond()


def _wait_matched(node, pubs, timeout_s=15.0):
    return _spin_until(node, lambda: all(p.get_subscription_count() > 0 for p in pubs), timeout_s)


def test_attitude_node_fed_nan_publishes_no_nan(ros_node):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from sensor_msgs.msg import Imu, JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from flap_control import messages as M

    proc = NodeProcess('attitude_node')
    try:
        n = ros_node
        pose_pub = n.create_publisher(PoseStamped, C.POSE.name, C.topic_qos(C.POSE))
        rate_pub = n.create_publisher(Imu, C.IMU_FILTERED.name, C.topic_qos(C.IMU_FILTERED))
        sp_pub = n.create_publisher(MultiDOFJointTrajectory, C.SETPOINT_ATTITUDE.name, C.topic_qos(C.SETPOINT_ATTITUDE))
        cmds, torques, status = [], [], []
        n.create_subscription(JointState, C.ACTUATOR_COMMAND.name, cmds.append, C.topic_qos(C.ACTUATOR_COMMAND))
        n.create_subscription(Vector3Stamped, C.TORQUE_COMMAND.name, torques.append, C.topic_qos(C.TORQUE_COMMAND))
        n.create_subscription(DiagnosticArray, C.CONTROL_STATUS.name, status.append, C.topic_qos(C.CONTROL_STATUS))
        assert _wait_matched(n, [pose_pub, rate_pub, sp_pub]), proc.stop()
        _spin_until(n, lambda: False, 0.5)
        nan = float('nan')
        R = np.eye(3)
        for k in range(60):
            t = (k + 1) * 10_000_000
            bad_pose = k % 3 == 1
            pose = make_pose_stamped(t, C.FRAME_WORLD, [0, 0, 1.5], R)
            if bad_pose:
                pose.pose.orientation.x = nan
            imu = Imu()
            imu.header.stamp = ns_to_stamp(t)
            imu.angular_velocity.x = nan if k % 4 == 2 else 0.1
            pose_pub.publish(pose)
            rate_pub.publish(imu)
            rclpy.spin_once(n, timeout_sec=0.005)
            sp = M.setpoint_msg(t, [0, 0, 1.5], R, [0, 0, 0], [0.2, nan if k % 5 == 3 else 0.0, 0.0], [0, 0, 0], [0, 0, 0])
            sp_pub.publish(sp)
            _spin_until(n, lambda: len(cmds) > k, 0.1)
        _spin_until(n, lambda: len(cmds) >= 60, 5.0)
    finally:
        out = proc.stop()
    assert len(cmds) >= 50, out                       # the node answered (nearly) every tick
    for m in cmds:
        assert all(math.isfinite(v) for v in m.position), m
        assert set(m.name) == {'wing_bias_left', 'wing_bias_right', 'rudder'}
    for m in torques:
        assert math.isfinite(m.vector.x) and math.isfinite(m.vector.y) and math.isfinite(m.vector.z)
    levels = [s.status[0].level for s in status]
    assert b'\x01' in levels, (levels, out)            # the NaN setpoints were reported
    assert any(abs(v) > 1e-6 for m in cmds for v in m.position)   # and real ticks computed commands


def test_filter_node_fed_nan_publishes_no_nan_and_stale_trajectory_holds(ros_node):
    from geometry_msgs.msg import Vector3Stamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Imu, JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from flap_control import messages as M

    filt = NodeProcess('filter_node', {'publish_period_s': 0.0})
    traj = NodeProcess('trajectory_node', {'task': 'hover'})
    try:
        n = ros_node
        imu_pub = n.create_publisher(Imu, C.IMU.name, C.topic_qos(C.IMU))
        odom_pub = n.create_publisher(Odometry, C.ODOM.name, C.topic_qos(C.ODOM))
        dist_pub = n.create_publisher(Vector3Stamped, C.ESO_DISTURBANCE.name, C.topic_qos(C.ESO_DISTURBANCE))
        sp_pub = n.create_publisher(MultiDOFJointTrajectory, C.SETPOINT_POSITION.name, C.topic_qos(C.SETPOINT_POSITION))
        filtered, cmds, att = [], [], []
        n.create_subscription(Imu, C.IMU_FILTERED.name, filtered.append, C.topic_qos(C.IMU_FILTERED))
        n.create_subscription(JointState, C.ACTUATOR_COMMAND.name, cmds.append, C.topic_qos(C.ACTUATOR_COMMAND))
        n.create_subscription(MultiDOFJointTrajectory, C.SETPOINT_ATTITUDE.name, att.append, C.topic_qos(C.SETPOINT_ATTITUDE))
        assert _wait_matched(n, [imu_pub, odom_pub, dist_pub, sp_pub])
        _spin_until(n, lambda: False, 0.5)
        nan = float('nan')
        for k in range(200):
            t = (k + 1) * 1_000_000
            imu = Imu()
            imu.header.stamp = ns_to_stamp(t)
            imu.angular_velocity.x = nan if k % 2 else 1.0
            imu.angular_velocity.z = -0.5
            imu_pub.publish(imu)
            rclpy.spin_once(n, timeout_sec=0.001)
        for k in range(45):
            t = (k + 1) * 10_000_000
            # odometry: NaN every third tick, and none at all after tick 20 (stale)
            if k < 20:
                o = M.odometry(t, [0, 0, nan if k % 3 == 0 else 1.5], [0, 0, 0], (0, 0, 0, 1))
                odom_pub.publish(o)
                dist_pub.publish(M.vector3_stamped(t, C.FRAME_WORLD, [0, 0, 0]))
            sp_pub.publish(M.setpoint_msg(t, [0, 0, 1.6], np.eye(3), [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]))
            _spin_until(n, lambda: False, 0.02)
        _spin_until(n, lambda: len(filtered) >= 80 and len(cmds) >= 40, 5.0)
    finally:
        out_f, out_t = filt.stop(), traj.stop()
    assert len(filtered) >= 50, out_f
    for m in filtered:
        v = m.angular_velocity
        assert math.isfinite(v.x) and math.isfinite(v.y) and math.isfinite(v.z)
    assert 'non-finite angular velocity' in out_f
    assert len(cmds) >= 10, out_t                     # (reliable depth 10: a loaded machine may drop some)
    for m in cmds:
        assert m.name == ['flap_frequency'] and all(math.isfinite(v) for v in m.position)
    for m in att:
        q = m.points[0].transforms[0].rotation
        assert all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w))
    assert 'older than input_timeout_s' in out_t             # stale odometry was reported


def _statuses(msgs) -> list:
    """[(level, message, {key: value})] of DiagnosticArray messages."""
    return [(m.status[0].level, m.status[0].message, {kv.key: kv.value for kv in m.status[0].values}) for m in msgs]


def _all_finite(*values) -> bool:
    return all(math.isfinite(v) for v in values)


def test_attitude_and_eso_nodes_survive_huge_finite_poses(ros_node):
    """One pose with orientation.x = 1e308 or position.z = 1e300 used to raise in quat_to_rot
    (attitude) and overflow downstream (ESO odometry -> thrust); now each is dropped at the edge."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Imu, JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from flap_control import messages as M

    att = NodeProcess('attitude_node')
    eso = NodeProcess('eso_node', {'publish_period_s': 0.0})
    try:
        n = ros_node
        pose_pub = n.create_publisher(PoseStamped, C.POSE.name, C.topic_qos(C.POSE))
        rate_pub = n.create_publisher(Imu, C.IMU_FILTERED.name, C.topic_qos(C.IMU_FILTERED))
        sp_pub = n.create_publisher(MultiDOFJointTrajectory, C.SETPOINT_ATTITUDE.name, C.topic_qos(C.SETPOINT_ATTITUDE))
        cmds, torques, odom, dist, status = [], [], [], [], []
        n.create_subscription(JointState, C.ACTUATOR_COMMAND.name, cmds.append, C.topic_qos(C.ACTUATOR_COMMAND))
        n.create_subscription(Vector3Stamped, C.TORQUE_COMMAND.name, torques.append, C.topic_qos(C.TORQUE_COMMAND))
        n.create_subscription(Odometry, C.ODOM.name, odom.append, C.topic_qos(C.ODOM))
        n.create_subscription(Vector3Stamped, C.ESO_DISTURBANCE.name, dist.append, C.topic_qos(C.ESO_DISTURBANCE))
        n.create_subscription(DiagnosticArray, C.CONTROL_STATUS.name, status.append, C.topic_qos(C.CONTROL_STATUS))
        assert _wait_matched(n, [pose_pub, rate_pub, sp_pub]), (att.stop(), eso.stop())
        _spin_until(n, lambda: False, 0.5)
        R = np.eye(3)
        for k in range(60):
            t = (k + 1) * 10_000_000
            pose = make_pose_stamped(t, C.FRAME_WORLD, [0, 0, 1.5], R)
            if k % 6 == 2:
                pose.pose.orientation.x = 1e308
            if k % 6 == 4:
                pose.pose.position.z = 1e300
            imu = Imu()
            imu.header.stamp = ns_to_stamp(t)
            imu.angular_velocity.x = 0.1
            pose_pub.publish(pose)
            rate_pub.publish(imu)
            rclpy.spin_once(n, timeout_sec=0.005)
            sp_pub.publish(M.setpoint_msg(t, [0, 0, 1.5], R, [0, 0, 0], [0.2, 0.0, 0.0], [0, 0, 0], [0, 0, 0]))
            _spin_until(n, lambda: len(cmds) > k, 0.1)
        _spin_until(n, lambda: len(cmds) >= 60 and len(odom) >= 35, 5.0)
        alive = (att.proc.poll(), eso.proc.poll())
    finally:
        out_a, out_e = att.stop(), eso.stop()
    assert alive == (None, None), (out_a, out_e)          # neither node died
    assert len(cmds) >= 50, out_a
    assert all(_all_finite(*m.position) for m in cmds)
    assert all(_all_finite(m.vector.x, m.vector.y, m.vector.z) for m in torques + dist)
    assert len(odom) >= 20, out_e                         # 40 good poses of 60 (a loaded machine may drop some)
    for m in odom:
        p, v = m.pose.pose.position, m.twist.twist.linear
        assert _all_finite(p.x, p.y, p.z, v.x, v.y, v.z) and abs(p.z) < 10.0
    st = _statuses(status)
    att_drop = [s for s in st if 'orientation quaternion norm' in s[1] and s[0] == b'\x01']
    eso_drop = [s for s in st if 'position.z beyond' in s[1]]
    assert att_drop and eso_drop, st
    assert all(int(v['dropped']) >= 1 for _, _, v in att_drop + eso_drop)
    assert max(int(v.get('dropped', 0)) for _, msg, v in st) >= 10      # the count grows with each drop
    assert 'dropped' in out_a and 'dropped' in out_e


def test_trajectory_node_survives_huge_odometry(ros_node):
    """odometry with position.z = 1e300 (OverflowError in thrust.py) or orientation.x = 1e308
    (quat_to_rot) is dropped; the node keeps answering every tick with finite outputs."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from flap_control import messages as M

    traj = NodeProcess('trajectory_node', {'task': 'hover'})
    try:
        n = ros_node
        odom_pub = n.create_publisher(Odometry, C.ODOM.name, C.topic_qos(C.ODOM))
        dist_pub = n.create_publisher(Vector3Stamped, C.ESO_DISTURBANCE.name, C.topic_qos(C.ESO_DISTURBANCE))
        sp_pub = n.create_publisher(MultiDOFJointTrajectory, C.SETPOINT_POSITION.name, C.topic_qos(C.SETPOINT_POSITION))
        cmds, thrust, att, status = [], [], [], []
        n.create_subscription(JointState, C.ACTUATOR_COMMAND.name, cmds.append, C.topic_qos(C.ACTUATOR_COMMAND))
        n.create_subscription(Vector3Stamped, C.THRUST_COMMAND.name, thrust.append, C.topic_qos(C.THRUST_COMMAND))
        n.create_subscription(MultiDOFJointTrajectory, C.SETPOINT_ATTITUDE.name, att.append, C.topic_qos(C.SETPOINT_ATTITUDE))
        n.create_subscription(DiagnosticArray, C.CONTROL_STATUS.name, status.append, C.topic_qos(C.CONTROL_STATUS))
        assert _wait_matched(n, [odom_pub, dist_pub, sp_pub]), traj.stop()
        _spin_until(n, lambda: False, 0.5)
        for k in range(40):
            t = (k + 1) * 10_000_000
            o = M.odometry(t, [0, 0, 1e300 if k % 5 == 2 else 1.5], [0, 0, 0], (1e308 if k % 5 == 4 else 0.0, 0, 0, 1))
            odom_pub.publish(o)
            dist_pub.publish(M.vector3_stamped(t, C.FRAME_WORLD, [0, 0, 0]))
            sp_pub.publish(M.setpoint_msg(t, [0, 0, 1.6], np.eye(3), [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]))
            _spin_until(n, lambda: len(cmds) > k, 0.1)
        _spin_until(n, lambda: len(cmds) >= 40, 5.0)
        alive = traj.proc.poll()
    finally:
        out = traj.stop()
    assert alive is None, out
    assert len(cmds) >= 20, out                       # (reliable depth 10: a loaded machine may drop some)
    assert all(m.name == ['flap_frequency'] and _all_finite(*m.position) for m in cmds)
    assert all(_all_finite(m.vector.x, m.vector.y, m.vector.z) for m in thrust)
    assert len(thrust) >= 10, out                         # the good ticks computed
    for m in att:
        q = m.points[0].transforms[0].rotation
        assert _all_finite(q.x, q.y, q.z, q.w)
    reasons = {s[1] for s in _statuses(status)}
    assert any('/flap/odom dropped: position.z beyond' in r for r in reasons), reasons
    assert any('/flap/odom dropped: orientation quaternion norm' in r for r in reasons), reasons


def test_filter_node_drops_a_huge_rate_and_recovers(ros_node):
    """One angular velocity of 1e308 used to leave the filter publishing inf, then NaN forever, with
    its status 'ok'; now the sample is dropped and reported (count 1) and the output stays finite and
    follows the input."""
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import Imu

    filt = NodeProcess('filter_node', {'publish_period_s': 0.0})
    try:
        n = ros_node
        imu_pub = n.create_publisher(Imu, C.IMU.name, C.topic_qos(C.IMU))
        filtered, status = [], []
        n.create_subscription(Imu, C.IMU_FILTERED.name, filtered.append, C.topic_qos(C.IMU_FILTERED))
        n.create_subscription(DiagnosticArray, C.CONTROL_STATUS.name, status.append, C.topic_qos(C.CONTROL_STATUS))
        assert _wait_matched(n, [imu_pub]), filt.stop()
        _spin_until(n, lambda: False, 0.5)
        for k in range(150):
            t = (k + 1) * 1_000_000
            imu = Imu()
            imu.header.stamp = ns_to_stamp(t)
            imu.angular_velocity.x = 1e308 if k == 40 else 1.0
            imu.angular_velocity.z = -0.5
            imu_pub.publish(imu)
            _spin_until(n, lambda: False, 0.002)
        _spin_until(n, lambda: len(filtered) >= 149 and len(status) >= 2, 5.0)
        alive = filt.proc.poll()
    finally:
        out = filt.stop()
    assert alive is None, out
    assert len(filtered) >= 100, out
    for m in filtered:
        v = m.angular_velocity
        assert _all_finite(v.x, v.y, v.z)
    last = filtered[-1].angular_velocity
    assert last.x == pytest.approx(1.0, abs=1e-6) and last.z == pytest.approx(-0.5, abs=1e-6)
    st = _statuses(status)
    assert st[0][0] == b'\x01' and 'angular velocity.x beyond 1000 rad/s' in st[0][1], st
    assert st[0][2] == {'dropped': '1'}
    assert st[-1][0] == b'\x00' and st[-1][2] == {'dropped': '1'}, st      # back to OK, the count kept
