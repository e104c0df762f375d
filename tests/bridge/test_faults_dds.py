"""bridge_node as a real process over DDS (loopback) under faults: a frozen or backwards-stamped
mocap stream trips the pose timeout and never re-arms; under use_sim_time without /clock it refuses
to arm, and with /clock it fails safe on wall time once every input (the clock too) stops."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flap_bridge.channel_map import ChannelMap
from flap_bridge.protocols import get_protocol

from bridge_pty import PtyPort

pytestmark = pytest.mark.ros

CMD = {'wing_bias_left': 0.1, 'wing_bias_right': -0.2, 'rudder': 0.3, 'flap_frequency': 15.0}
SLACK_S = 0.5           # DDS delivery + scheduling on a loaded 2-core machine, on top of the timeout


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


@pytest.fixture
def rig(tmp_path):
    made = []

    def make(**kw):
        made.append(Rig(tmp_path, **kw))
        return made[-1]
    yield make
    for r in made:
        rc, out = r.close()
        assert rc == 0, out[-3000:]


def test_frozen_then_backwards_mocap_stamps_fail_safe_over_dds(rig):
    from flap_bridge.config import load_bridge_config
    r = rig()
    pose_timeout = load_bridge_config()['safety']['pose_timeout_s']
    r.spin_until(lambda: len(r.port.snapshot()) > 5, 20, 'frames on the pty')
    r.arm_until_ok()
    t_armed = time.monotonic()
    r.spin_until(lambda: any(t > t_armed and v == r.want_cmd for t, v in r.port.snapshot()), 5, 'commanded frame')
    k_freeze = r.k
    frozen = r.t0_ns + k_freeze * 10_000_000
    r.pose_stamp_ns = lambda k: frozen                     # the same stamped pose, still 100 Hz
    t_event = time.monotonic()
    t_fs = r.failsafe_after(t_event, 5)
    print(f'frozen mocap stamp: failsafe frame {1e3 * (t_fs - t_event):.0f} ms later')
    assert t_fs - t_event < pose_timeout + SLACK_S
    ok, why = r.call_arm()
    assert not ok and 'stale mocap pose' in why
    r.pose_stamp_ns = lambda k: frozen - (k - k_freeze) * 10_000_000    # running backwards
    r.spin_for(0.3)
    ok, why = r.call_arm()
    assert not ok and 'stale mocap pose' in why, why
    tail = [v for t, v in r.port.snapshot() if t > t_fs]
    assert tail and all(v == r.want_fs for v in tail)


def test_sim_time_without_clock_never_arms_and_fails_safe_on_wall_time(rig):
    from flap_bridge.config import load_bridge_config
    r = rig(extra_params=['use_sim_time:=true'], clock=True)
    timeout = load_bridge_config()['safety']['command_timeout_s']
    r.clock_ns = lambda k: None                            # no /clock yet: ROS time stays 0
    r.cmd_stamp_ns = r.pose_stamp_ns = lambda k: 1_000_000_000 + k * 10_000_000
    r.spin_until(lambda: len(r.port.snapshot()) > 5, 20, 'frames on the pty')
    r.spin_until(lambda: r.k > 100, 5, 'a second of inputs')
    ok, why = r.call_arm()
    assert not ok and 'sim time has not started' in why, why
    assert all(v == r.want_fs for _, v in r.port.snapshot())
    # /clock starts with the inputs' time: arms on this pty link
    r.clock_ns = r.cmd_stamp_ns
    r.arm_until_ok()
    t_armed = time.monotonic()
    r.spin_until(lambda: any(t > t_armed and v == r.want_cmd for t, v in r.port.snapshot()), 5, 'commanded frame')
    # everything stops, /clock included (ROS time stands still): wall time still trips the failsafe
    r.clock_ns = r.cmd_stamp_ns = r.pose_stamp_ns = lambda k: None
    t_event = time.monotonic()
    t_fs = r.failsafe_after(t_event, 5)
    print(f'sim time, all inputs and /clock stop: failsafe frame {1e3 * (t_fs - t_event):.0f} ms later')
    assert t_fs - t_event < timeout + SLACK_S
