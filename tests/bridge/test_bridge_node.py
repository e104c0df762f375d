"""bridge_node as a real process over DDS (loopback): commands in -> bytes on the pty; mocap in ->
/flap/pose + /flap/imu; arm service; failsafe on mocap loss seen on the wire and in /flap/bridge/status."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import pytest

from flap_bridge.channel_map import ChannelMap
from flap_bridge.protocols import get_protocol

from bridge_pty import PtyPort

pytestmark = pytest.mark.ros

CMD = {'wing_bias_left': 0.1, 'wing_bias_right': -0.2, 'rudder': 0.3, 'flap_frequency': 15.0}


def arm_until_ok(node, client, spin_until, timeout_s=10.0):
    """Call the arm service until it succeeds (the reliable command stream may still be matching)."""
    import rclpy
    from std_srvs.srv import SetBool
    deadline = time.monotonic() + timeout_s
    while True:
        fut = client.call_async(SetBool.Request(data=True))
        spin_until(lambda: fut.done(), 5, 'arm service')
        if fut.result().success:
            return
        assert time.monotonic() < deadline, fut.result().message
        end = time.monotonic() + 0.1
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.02)


def test_bridge_node_end_to_end(tmp_path):
    import numpy as np
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Imu, JointState
    from std_srvs.srv import SetBool

    from geometry_msgs.msg import TransformStamped

    from flap_msgs_py.contract import (ACTUATOR_COMMAND, BRIDGE_ARM, BRIDGE_STATUS, FRAME_BODY, FRAME_WORLD, IMU, POSE,
                                       TF, qos_profile, topic_qos)
    from flap_msgs_py.conversions import make_joint_state, make_pose_stamped, rot_from_euler_zyx

    link = str(tmp_path / 'ttyFLAP')
    proto = get_protocol('multiprotocol')
    cmap = ChannelMap.from_config()
    port = PtyPort(link, proto)
    proc = subprocess.Popen([sys.executable, '-m', 'flap_bridge.bridge_node', '--ros-args', '-p', f'port:={link}',
                             '-p', 'mocap_topic:=/test/mocap/pose'], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node('bridge_test')
    got = {'pose': [], 'imu': [], 'status': [], 'tf': []}
    node.create_subscription(PoseStamped, POSE.name, lambda m: got['pose'].append(m), topic_qos(POSE))
    node.create_subscription(TransformStamped, TF.name, lambda m: got['tf'].append(m), topic_qos(TF))
    node.create_subscription(Imu, IMU.name, lambda m: got['imu'].append(m), topic_qos(IMU))
    node.create_subscription(DiagnosticArray, BRIDGE_STATUS.name, lambda m: got['status'].append(m),
                             topic_qos(BRIDGE_STATUS))
    cmd_pub = node.create_publisher(JointState, ACTUATOR_COMMAND.name, topic_qos(ACTUATOR_COMMAND))
    mocap_pub = node.create_publisher(PoseStamped, '/test/mocap/pose', qos_profile('sensor'))
    arm = node.create_client(SetBool, BRIDGE_ARM.name)
    want_cmd = [proto.us_to_value(u) for u in cmap.to_us(CMD)]
    want_fs = [proto.us_to_value(u) for u in cmap.failsafe_us()]
    state = {'k': 0, 'mocap': True}

    sent_at: list = []       # wall times (the bridge status's stamps) of the command messages published here

    def tick():
        k = state['k']
        state['k'] += 1
        now = time.time()
        sent_at.extend((now, now))
        t_ns = 1_000_000_000 + k * 10_000_000
        cmd_pub.publish(make_joint_state(t_ns, {'wing_bias_left': CMD['wing_bias_left'], 'rudder': CMD['rudder']}))
        cmd_pub.publish(make_joint_state(t_ns, {'wing_bias_right': CMD['wing_bias_right'],
                                                'flap_frequency': CMD['flap_frequency']}))   # merged by name
        if state['mocap']:
            mocap_pub.publish(make_pose_stamped(t_ns, 'world', [0.1, 0.2, 1.5], rot_from_euler_zyx(0, 0, 1.0 * k * 0.01)))

    node.create_timer(0.01, tick)

    def spin_until(pred, timeout_s, what):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.02)
            if pred():
                return
        out = ''
        if proc.poll() is not None:
            out = proc.stdout.read()
        raise AssertionError(f'timed out waiting for {what}; bridge output: {out}')

    try:
        spin_until(lambda: len(port.snapshot()) > 5, 20, 'frames on the pty')
        assert all(v == want_fs for _, v in port.snapshot())            # disarmed: failsafe only
        assert arm.wait_for_service(timeout_sec=10)
        spin_until(lambda: len(got['pose']) > 5 and len(got['imu']) > 5 and len(got['tf']) > 5, 10,
                   '/flap/pose, /flap/imu and /flap/tf')
        poses = {(p.header.stamp.sec, p.header.stamp.nanosec): p for p in got['pose']}
        tf, pose = next((t, poses[k]) for t in reversed(got['tf'])
                        if (k := (t.header.stamp.sec, t.header.stamp.nanosec)) in poses)
        assert (tf.header.frame_id, tf.child_frame_id) == (FRAME_WORLD, FRAME_BODY)     # world->base_link = mocap
        assert (tf.transform.translation.z, tf.transform.rotation) == (pose.pose.position.z, pose.pose.orientation)
        # Armed -> the commanded frame on the wire, on the first arming (no failsafe may latch after it)
        arm_until_ok(node, arm, spin_until)
        t_armed = time.monotonic()
        spin_until(lambda: any(t > t_armed and v == want_cmd for t, v in port.snapshot()), 5, 'commanded frame')
        imu = got['imu'][-1]
        assert imu.linear_acceleration_covariance[0] == -1.0
        assert imu.angular_velocity.z == pytest.approx(1.0, abs=0.05)   # yaw rate 1 rad/s from rotations
        assert got['pose'][-1].pose.position.z == pytest.approx(1.5)
        # mocap stops -> failsafe on the wire, latched, reported in the status
        state['mocap'] = False
        t_stop = time.monotonic()
        spin_until(lambda: any(t > t_stop and v == want_fs for t, v in port.snapshot()), 3, 'failsafe frame')
        t_fs = next(t for t, v in port.snapshot() if t > t_stop and v == want_fs)
        print(f'failsafe frame {1e3 * (t_fs - t_stop):.0f} ms after the last mocap frame was sent')
        # pose timeout + TX period + a wide allowance: this process and the bridge share a loaded
        # 2-core machine with DDS threads (the tight one-period bound is asserted in test_serial.py)
        assert t_fs - t_stop < 0.1 + 0.02 + 0.5
        n = len(got['status'])
        spin_until(lambda: len(got['status']) > n + 1, 5, 'status')
        last_status = got['status'][-1]
        kv = {v.key: v.value for v in last_status.status[0].values}
        print('bridge status:', kv)
        # The bytes that left the port: the configured rate, never a gap over the module's 70 ms. The
        # reader thread here shares this process's GIL with the spin loop and can be late itself: then
        # the frames wait in the pty and come out of one read together (the same arrival time). The TX
        # loop writes at most 2 frames back to back, so a gap followed by >= 3 frames of one read is
        # this reader's lateness (printed), any other gap over 70 ms fails. The bridge's own gap,
        # taken after each write, is checked below too.
        snap = port.snapshot()
        ts = np.array([t for t, _ in snap])
        gaps = np.diff(ts)
        in_read = np.array([int(np.sum(ts == t)) for t in ts])        # frames that arrived with frame i
        big = [(round(ts[i] - ts[0], 3), round(g * 1e3), int(in_read[i + 1])) for i, g in enumerate(gaps) if g > 0.03]
        print(f'pty: {len(ts)} frames over {ts[-1] - ts[0]:.2f} s, gap max {1e3 * gaps.max():.1f} ms, '
              f'p99 {1e3 * np.percentile(gaps, 99):.1f} ms; gaps > 30 ms (t, ms, frames in the next read): {big}')
        tx_gaps = [b for b in big if b[1] >= 70 and b[2] < 3]
        assert not tx_gaps, tx_gaps
        assert kv['state'] == 'failsafe' and 'stale mocap pose' in kv['reason']
        assert abs(float(kv['tx_rate_hz']) - 50.0) < 5 and kv['tx_late_ticks'] == '0' and kv['connected'] == 'True'
        assert float(kv['tx_max_gap_s']) < 0.070
        assert kv['tx_realtime'].startswith(('SCHED_FIFO', 'not permitted'))   # config: realtime_priority 10
        # two partial messages per tick; the bridge's measured command rate (over the second before its
        # status stamp) against what this process published in that same second (wall clock)
        # (delivery may lag publishing by a few hundred ms on a loaded machine: measured once, 199.6 Hz
        # received against 150 sent in the same wall second, so the bound brackets windows shifted
        # by up to 0.5 s)
        t_status = last_status.header.stamp.sec + 1e-9 * last_status.header.stamp.nanosec
        counts = [sum(1 for t in sent_at if t_status - 1.0 - lag < t <= t_status - lag) for lag in (0.0, 0.25, 0.5)]
        print(f'commands: bridge measured {kv["command_rate_hz"]} Hz, this test sent {counts} in that second '
              f'(and 0.25 s, 0.5 s earlier)')
        assert 0.8 * min(counts) < float(kv['command_rate_hz']) < 1.2 * max(counts) + 5, (kv['command_rate_hz'], counts)
    finally:
        node.destroy_node()
        rclpy.shutdown()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            rc = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            rc = proc.wait(timeout=5)
        port.close()
    assert rc == 0, proc.stdout.read()[-3000:]


def test_bridge_node_qualisys_source(tmp_path):
    """mocap_source qualisys: the node's qtm-rt client reads the fake QTM server; /flap/pose carries
    the body (mm -> m); NaN frames (untracked) publish no pose and trip the failsafe when armed."""
    import numpy as np
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from std_srvs.srv import SetBool

    from flap_msgs_py.contract import ACTUATOR_COMMAND, BRIDGE_ARM, POSE, topic_qos
    from flap_msgs_py.conversions import make_joint_state

    from fake_qtm import FakeQtm

    nan_from = {'k': None}

    def frames(k):
        if nan_from['k'] is not None and k >= nan_from['k']:
            return [([math.nan] * 3, np.full((3, 3), math.nan))]
        return [([100.0, -200.0, 1500.0], np.eye(3))]

    link = str(tmp_path / 'ttyFLAP')
    proto = get_protocol('multiprotocol')
    cmap = ChannelMap.from_config()
    want_fs = [proto.us_to_value(u) for u in cmap.failsafe_us()]
    port = PtyPort(link, proto)
    with FakeQtm(['flapper'], frames, rate_hz=100.0, max_time_s=60.0) as srv:
        proc = subprocess.Popen([sys.executable, '-m', 'flap_bridge.bridge_node', '--ros-args', '-p', f'port:={link}',
                                 '-p', 'mocap_source:=qualisys', '-p', 'qualisys_host:=127.0.0.1',
                                 '-p', f'qualisys_port:={srv.port}', '-p', 'qualisys_body:=flapper'],
                                start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        rclpy.init()
        node = rclpy.create_node('bridge_qtm_test')
        poses = []
        node.create_subscription(PoseStamped, POSE.name, lambda m: poses.append(m), topic_qos(POSE))
        cmd_pub = node.create_publisher(JointState, ACTUATOR_COMMAND.name, topic_qos(ACTUATOR_COMMAND))
        node.create_timer(0.01, lambda: cmd_pub.publish(make_joint_state(time.time_ns(), CMD)))   # stamps advance
        arm = node.create_client(SetBool, BRIDGE_ARM.name)

        def spin_until(pred, timeout_s, what):
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.02)
                if pred():
                    return
            raise AssertionError(f'timed out waiting for {what}')

        try:
            spin_until(lambda: len(poses) > 5, 20, '/flap/pose from Qualisys')
            p = poses[-1].pose.position
            assert (p.x, p.y, p.z) == (pytest.approx(0.1), pytest.approx(-0.2), pytest.approx(1.5))
            assert arm.wait_for_service(timeout_sec=10)
            arm_until_ok(node, arm, spin_until)
            nan_from['k'] = srv.frames_sent
            t_nan = time.monotonic()
            spin_until(lambda: any(t > t_nan and v == want_fs for t, v in port.snapshot()), 5,
                       'failsafe after NaN frames')
            n = len(poses)
            spin_until(lambda: False if time.monotonic() - t_nan < 0.5 else True, 2, 'a moment')
            assert len(poses) <= n + 2                 # untracked frames publish no pose
        finally:
            node.destroy_node()
            rclpy.shutdown()
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
            try:
                rc = proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                rc = proc.wait(timeout=5)
            port.close()
    assert rc == 0, proc.stdout.read()[-3000:]
