"""The simulator-side RC receiver: bridge -> pty -> receiver -> joint values (pure, then over DDS)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from flap_bridge.channel_map import ChannelMap
from flap_bridge.core import BridgeCore
from flap_bridge.rc_receiver import RcReceiver

_F = ChannelMap.from_config().specs['flap_frequency']
# a frequency inside the robot's band (the band comes from the robot config's trim result)
CMD = {'wing_bias_left': 0.25, 'wing_bias_right': -0.15, 'rudder': -0.3,
       'flap_frequency': round(0.5 * (_F.value_min + _F.value_max), 2)}


class Collect:
    def __init__(self):
        self.items = []
        self.lock = threading.Lock()

    def __call__(self, values, failsafe, now_s):
        with self.lock:
            self.items.append((now_s, values, failsafe))


@pytest.mark.parametrize('protocol', ['multiprotocol', 'sbus', 'crsf'])
def test_bridge_to_receiver_over_pty(bridge_cfg, protocol):
    bridge_cfg['serial']['protocol'] = protocol
    core = BridgeCore(bridge_cfg)
    got = Collect()
    rx = RcReceiver(core.protocol, core.channel_map, got, link=bridge_cfg['serial']['port']).start()
    core.start()
    try:
        deadline = time.monotonic() + 3
        while not got.items:
            assert time.monotonic() < deadline, 'no frame decoded'
            time.sleep(0.01)
        _, first, fs = got.items[-1]
        assert not fs and first['flap_frequency'] == pytest.approx(0.0, abs=0.05)   # disarmed: motor stop
        for _ in range(50):
            now = time.monotonic()
            core.on_command(CMD, now, now)
            core.on_mocap(int(now * 1e9), [0, 0, 1.5], np.eye(3), now)
            if core.arm(now)[0]:
                break
            time.sleep(0.01)
        t_arm = time.monotonic()
        for _ in range(20):
            now = time.monotonic()
            core.on_command(CMD, now, now)
            core.on_mocap(int(now * 1e9), [0, 0, 1.5], np.eye(3), now)
            time.sleep(0.01)
        after = [v for t, v, f in got.items if t > t_arm + 0.05 and not f]
        assert after
        # quantisation: one protocol step is 1/1.6 us -> 0.0008 rad on the servos, 0.013 Hz on the motor
        for k, v in CMD.items():
            assert after[-1][k] == pytest.approx(v, abs=0.02 if k == 'flap_frequency' else 0.002)
        # signal loss: the bridge stops -> receiver failsafe within signal_loss_s + a poll
        core.stop()
        t_stop = time.monotonic()
        deadline = t_stop + 1
        while not any(f for t, v, f in got.items if t > t_stop):
            assert time.monotonic() < deadline, 'receiver did not detect signal loss'
            time.sleep(0.01)
        t_fs, v_fs, _ = next((t, v, f) for t, v, f in got.items if t > t_stop and f)
        assert v_fs['flap_frequency'] == 0.0 and v_fs['rudder'] == 0.0
    finally:
        core.stop()
        rx.stop()


@pytest.mark.ros
def test_rc_receiver_node_publishes_decoded_commands(tmp_path):
    import rclpy
    from sensor_msgs.msg import JointState

    from flap_msgs_py.contract import ACTUATOR_COMMAND, topic_qos
    from flap_msgs_py.conversions import joint_state_to_dict

    link = str(tmp_path / 'ttyRC')
    proc = subprocess.Popen([sys.executable, '-m', 'flap_bridge.rc_receiver_node', '--ros-args', '-p', f'link:={link}',
                             '-p', 'output_topic:=/test/hil/command'], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node('rc_receiver_test')
    msgs = []
    node.create_subscription(JointState, '/test/hil/command', lambda m: msgs.append(joint_state_to_dict(m)),
                             topic_qos(ACTUATOR_COMMAND))
    cmap = ChannelMap.from_config()
    from flap_bridge.protocols import get_protocol
    proto = get_protocol('multiprotocol')
    try:
        deadline = time.monotonic() + 20
        while not os.path.islink(link):
            assert time.monotonic() < deadline and proc.poll() is None, 'receiver did not create its link'
            time.sleep(0.05)
        fd = os.open(link, os.O_WRONLY | os.O_NOCTTY)
        frame = proto.encode_us(cmap.to_us(CMD))
        deadline = time.monotonic() + 10
        while len(msgs) < 5:
            assert time.monotonic() < deadline, 'no JointState from the receiver'
            os.write(fd, frame)
            rclpy.spin_once(node, timeout_sec=0.02)
        os.close(fd)
        for k, v in CMD.items():
            assert msgs[-1][k] == pytest.approx(v, abs=0.02)
    finally:
        node.destroy_node()
        rclpy.shutdown()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        rc = proc.wait(timeout=10)
    assert rc == 0, proc.stdout.read()[-2000:]
    assert not os.path.lexists(link)
