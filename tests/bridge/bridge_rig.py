"""Helper for the bridge's DDS tests: bridge_node as a real process on a pty link, and a test node
publishing commands, mocap (and /clock) at 100 Hz with stamps the test chooses."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np

from flap_bridge.channel_map import ChannelMap
from flap_bridge.protocols import get_protocol

from bridge_pty import PtyPort

CMD = {'wing_bias_left': 0.1, 'wing_bias_right': -0.2, 'rudder': 0.3, 'flap_frequency': 15.0}


class Rig:
    """bridge_node on a pty + a test node publishing commands and mocap (and /clock) at 100 Hz;
    `stamp_ns(k)` -> the stamp of tick k (None: that tick publishes nothing)."""

    def __init__(self, tmp_path, extra_params=(), clock=False):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_srvs.srv import SetBool

        from flap_msgs_py.contract import ACTUATOR_COMMAND, BRIDGE_ARM, qos_profile, topic_qos

        link = str(tmp_path / 'ttyFLAP')
        self.proto = get_protocol('multiprotocol')
        cmap = ChannelMap.from_config()
        self.want_cmd = [self.proto.us_to_value(u) for u in cmap.to_us(CMD)]
        self.want_fs = [self.proto.us_to_value(u) for u in cmap.failsafe_us()]
        self.port = PtyPort(link, self.proto)
        params = ['-p', f'port:={link}', '-p', 'mocap_topic:=/test/mocap/pose']
        for p in extra_params:
            params += ['-p', p]
        self.proc = subprocess.Popen([sys.executable, '-m', 'flap_bridge.bridge_node', '--ros-args', *params],
                                     start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node('bridge_fault_test')
        self.cmd_pub = self.node.create_publisher(JointState, ACTUATOR_COMMAND.name, topic_qos(ACTUATOR_COMMAND))
        self.mocap_pub = self.node.create_publisher(PoseStamped, '/test/mocap/pose', qos_profile('sensor'))
        self.clock_pub = self.node.create_publisher(Clock, '/clock', 10) if clock else None
        self.arm_client = self.node.create_client(SetBool, BRIDGE_ARM.name)
        self.SetBool = SetBool
        self.k = 0
        self.t0_ns = time.time_ns()
        self.cmd_stamp_ns = self.pose_stamp_ns = self.clock_ns = lambda k: self.t0_ns + k * 10_000_000
        self.node.create_timer(0.01, self._tick)

    def _tick(self):
        from rosgraph_msgs.msg import Clock

        from flap_msgs_py.conversions import make_joint_state, make_pose_stamped, ns_to_stamp
        k, self.k = self.k, self.k + 1
        if self.clock_pub is not None and self.clock_ns(k) is not None:
            self.clock_pub.publish(Clock(clock=ns_to_stamp(self.clock_ns(k))))
        if self.cmd_stamp_ns(k) is not None:
            self.cmd_pub.publish(make_joint_state(self.cmd_stamp_ns(k), CMD))
        if self.pose_stamp_ns(k) is not None:
            self.mocap_pub.publish(make_pose_stamped(self.pose_stamp_ns(k), 'world', [0.1, 0.2, 1.5], np.eye(3)))

    def spin_until(self, pred, timeout_s, what):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.rclpy.spin_once(self.node, timeout_sec=0.02)
            if pred():
                return
        out = self.proc.stdout.read() if self.proc.poll() is not None else ''
        raise AssertionError(f'timed out waiting for {what}; bridge output: {out}')

    def spin_for(self, s):
        end = time.monotonic() + s
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.01)

    def call_arm(self) -> tuple[bool, str]:
        assert self.arm_client.wait_for_service(timeout_sec=10)
        fut = self.arm_client.call_async(self.SetBool.Request(data=True))
        self.spin_until(lambda: fut.done(), 5, 'arm service')
        return fut.result().success, fut.result().message

    def arm_until_ok(self, timeout_s=10.0):
        deadline = time.monotonic() + timeout_s
        while True:
            ok, why = self.call_arm()
            if ok:
                return
            assert time.monotonic() < deadline, why
            self.spin_for(0.05)

    def failsafe_after(self, t0, timeout_s):
        self.spin_until(lambda: any(t > t0 and v == self.want_fs for t, v in self.port.snapshot()), timeout_s,
                        'failsafe frame')
        return next(t for t, v in self.port.snapshot() if t > t0 and v == self.want_fs)

    def close(self):
        self.node.destroy_node()
        self.rclpy.shutdown()
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
        try:
            rc = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            rc = self.proc.wait(timeout=5)
        self.port.close()
        return rc, self.proc.stdout.read()
