"""ControlStack (embedded graph) without the simulator: wiring, tick timing, merged commands, guards."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import make_pose_stamped, ns_to_stamp

from flap_control.stack import ControlStack
from flap_control.units import AttitudeUnit, EsoUnit, FilterUnit, ReferenceUnit, TrajectoryUnit


def _imu(t_ns, w=(0.0, 0.0, 0.0)):
    from sensor_msgs.msg import Imu
    m = Imu()
    m.header.stamp = ns_to_stamp(t_ns)
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
    m.orientation.w = 1.0
    return m


def _drive(stack, seconds, latency_ms=5, nan_every=0, p=(0.0, 0.0, 1.5)):
    """1 kHz IMU, 100 Hz pose delivered latency_ms late (like the simulator), on_tick every step."""
    outs = []
    for k in range(1, int(seconds * 1000) + 1):
        t = k * 1_000_000
        w = (0.01, -0.02, 0.0)
        if nan_every and k % nan_every == 0:
            w = (math.nan, 0.0, 0.0)
        got = stack.on_imu(t, _imu(t, w))
        if k % 10 == latency_ms % 10 and k >= latency_ms:
            pose = make_pose_stamped(t - latency_ms * 1_000_000, C.FRAME_WORLD, p, np.eye(3))
            if nan_every and k % (nan_every * 10) == latency_ms:
                pose.pose.position.x = math.nan
            got += stack.on_pose(t, pose)
        got += stack.on_tick(t)
        outs.append((t, got))
    return outs


@pytest.mark.parametrize('task', ['v_circle', 'a'])
def test_stack_ticks_every_10_ms_with_one_merged_command(task):
    stack = ControlStack.from_config(task=task, attitude_controller='tau2', trajectory_controller='u_t3')
    assert isinstance(stack.filter, FilterUnit) and isinstance(stack.eso, EsoUnit)
    assert isinstance(stack.reference, ReferenceUnit) and isinstance(stack.attitude, AttitudeUnit)
    assert (stack.trajectory is not None) == (task == 'v_circle')
    if stack.trajectory is not None:
        assert isinstance(stack.trajectory, TrajectoryUnit)
    outs = _drive(stack, 0.5)
    cmd_times = [t for t, got in outs for topic, _ in got if topic == C.ACTUATOR_COMMAND.name]
    assert cmd_times == list(range(10_000_000, 500_000_001, 10_000_000))      # boundaries, one each
    for t, got in outs:
        cmds = [m for topic, m in got if topic == C.ACTUATOR_COMMAND.name]
        for m in cmds:
            assert set(m.name) == set(C.ACTUATOR_JOINTS)
            assert all(math.isfinite(v) for v in m.position)
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t
    topics = {topic for _, got in outs for topic, _ in got}
    want = {C.IMU_FILTERED.name, C.ODOM.name, C.ESO_DISTURBANCE.name, C.TORQUE_COMMAND.name, C.SETPOINT_ATTITUDE.name}
    assert want <= topics
    assert (C.SETPOINT_POSITION.name in topics) == (task == 'v_circle')
    for u in stack.units:
        assert not set(u.inputs()) & set(C.SIM_ONLY_TOPICS), u.node_name


def test_stack_frequency_follows_thrust_and_band():
    stack = ControlStack.from_config(task='hover')
    r = stack.robot
    outs = _drive(stack, 0.3, p=(0.0, 0.0, 1.5))          # resting at the hover point
    f = [dict(zip(m.name, m.position))['flap_frequency'] for _, got in outs for topic, m in got
         if topic == C.ACTUATOR_COMMAND.name]
    assert all(r.f_min_hz <= v <= r.f_max_hz for v in f)
    assert f[-1] == pytest.approx(r.f_hover_hz, rel=0.05)          # hovering at the target: f ~ f_hover


def test_stack_fed_nan_publishes_no_nan_and_reports():
    stack = ControlStack.from_config(task='v_circle')
    outs = _drive(stack, 0.5, nan_every=7)
    for _, got in outs:
        for topic, m in got:
            for attr in ('position',):
                if hasattr(m, attr) and topic == C.ACTUATOR_COMMAND.name:
                    assert all(math.isfinite(v) for v in m.position)
            if topic in (C.TORQUE_COMMAND.name, C.THRUST_COMMAND.name, C.ESO_DISTURBANCE.name):
                assert all(math.isfinite(v) for v in (m.vector.x, m.vector.y, m.vector.z))
            if topic == C.IMU_FILTERED.name:
                assert math.isfinite(m.angular_velocity.x)
    ev = stack.health_events
    assert ev['filter_node'] > 0 and ev['eso_node'] > 0


def test_stack_without_rate_filter_reads_raw_imu():
    stack = ControlStack.from_config(task='a', use_rate_filter=False)
    assert stack.attitude.rates_topic == C.IMU.name
    assert C.IMU.name in stack.attitude.inputs()
    outs = _drive(stack, 0.1)
    assert any(topic == C.TORQUE_COMMAND.name for _, got in outs for topic, _ in got)


def test_bad_controller_name_names_the_choices():
    from flap_msgs_py.config import ConfigError
    with pytest.raises(ConfigError, match='tau1'):
        ControlStack.from_config(task='a', attitude_controller='tau7')
    with pytest.raises(ValueError, match='v_circle'):
        ControlStack.from_config(task='circle_of_doom')
