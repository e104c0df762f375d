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


def test_stack_drops_huge_finite_inputs_counts_them_and_publishes_finite():
    """Huge finite values (1e308 rates, a 1e300 m pose, a 1e308 quaternion) are no measurements:
    rejected at the edge like NaN, counted per unit; every output stays finite."""
    stack = ControlStack.from_config(task='v_circle')
    outs = []
    for k in range(1, 301):
        t = k * 1_000_000
        w = (1e308, 0.0, 0.0) if k % 50 == 0 else (0.01, -0.02, 0.0)
        got = stack.on_imu(t, _imu(t, w))
        if k % 10 == 5:
            pose = make_pose_stamped(t - 5_000_000, C.FRAME_WORLD, (0.0, 0.0, 1.5), np.eye(3))
            if k % 100 == 25:
                pose.pose.position.z = 1e300
            if k % 100 == 55:
                pose.pose.orientation.x = 1e308
            got += stack.on_pose(t, pose)
        got += stack.on_tick(t)
        outs += got
    for topic, m in outs:
        if topic == C.ACTUATOR_COMMAND.name:
            assert all(math.isfinite(v) for v in m.position)
        if hasattr(m, 'vector'):
            assert all(math.isfinite(v) for v in (m.vector.x, m.vector.y, m.vector.z))
        if hasattr(m, 'angular_velocity'):
            assert all(math.isfinite(v) for v in (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z))
        if hasattr(m, 'pose') and hasattr(m.pose, 'pose'):
            p = m.pose.pose.position
            assert all(math.isfinite(v) for v in (p.x, p.y, p.z)) and abs(p.z) < 10.0
    assert stack.filter.health.dropped == 6                  # k = 50, 100, ..., 300
    assert stack.eso.health.dropped == 6                     # 3 poses of 1e300 m, 3 of a 1e308 quaternion
    assert stack.attitude.health.dropped == 6                # it reads the same poses
    reasons = [m.status[0].message for topic, m in outs if topic == C.CONTROL_STATUS.name]
    assert any('position.z beyond 1000 m' in r for r in reasons), reasons
    assert any('orientation quaternion norm' in r for r in reasons), reasons
    assert stack.dropped_outputs == 0                        # the units never produced a non-finite value


def test_a_unit_whose_state_goes_non_finite_resets_and_reports():
    """Behind the edge (a record handed to the unit directly), a filter or observer driven to inf
    resets, publishes nothing non-finite and says so."""
    from flap_control.records import ImuSample, PoseSample
    stack = ControlStack.from_config(task='hover')
    f = stack.filter
    sample = ImuSample(0, 'imu', (0.0, 0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 0.0, 9.81))
    f.on_imu(sample)
    out = f.on_imu(sample._replace(t_ns=1_000_000, angular_velocity=(1e308, 0.0, 0.0)))
    out += f.on_imu(sample._replace(t_ns=2_000_000, angular_velocity=(1e308, 0.0, 0.0)))
    assert f.resets >= 1 and 'filter reset' in f.health.last_message
    assert all(topic == C.CONTROL_STATUS.name for topic, _ in out)
    out = f.on_imu(sample._replace(t_ns=20_000_000))        # starts again at the input
    assert [r.angular_velocity for topic, r in out if topic == C.IMU_FILTERED.name] == [(1.0, 0.0, 0.0)]
    e = stack.eso
    pose = PoseSample(0, 'world', (0.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0))
    e.on_pose(pose)
    out = e.on_pose(pose._replace(t_ns=10_000_000, position=(0.0, 0.0, math.inf)))
    assert e.resets == 1 and 'observer reset' in e.health.last_message
    assert all(topic == C.CONTROL_STATUS.name for topic, _ in out)


def _outputs_equal(a, b):
    return [t for t, _m in a] == [t for t, _m in b] and all(x == y for (_t, x), (_u, y) in zip(a, b))


def test_samples_give_the_same_outputs_as_messages_nan_and_huge_inputs_included():
    """on_imu_sample / on_pose_sample (the embedded runner's path, no rclpy messages) publish exactly
    what on_imu / on_pose publish for the messages of the same samples, rejections included."""
    a = ControlStack.from_config(task='v_circle')
    b = ControlStack.from_config(task='v_circle')
    for k in range(1, 301):
        t = k * 1_000_000
        w = (1e308, 0.0, 0.0) if k % 50 == 0 else (math.nan, 0.0, 0.0) if k % 70 == 0 else (0.01, -0.02, 0.003)
        acc, q = (0.1, -0.2, 9.7), (0.0, 0.0, 0.0, 1.0)
        m = _imu(t, w)
        m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = acc
        m.header.frame_id = C.FRAME_IMU
        out_a = a.on_imu(t, m)
        out_b = b.on_imu_sample(t, t, np.array(w), np.array(acc), np.array(q))
        if k % 10 == 5:
            p = (0.0, 0.0, 1e300 if k % 100 == 25 else 1.5)
            pose = make_pose_stamped(t - 5_000_000, C.FRAME_WORLD, p, np.eye(3))
            out_a += a.on_pose(t, pose)
            o = pose.pose.orientation
            out_b += b.on_pose_sample(t, t - 5_000_000, np.array(p), np.array([o.x, o.y, o.z, o.w]))
        out_a += a.on_tick(t)
        out_b += b.on_tick(t)
        assert _outputs_equal(out_a, out_b), k
    assert a.filter.health.dropped == b.filter.health.dropped == 10     # 6 huge + 4 NaN rates
    assert a.eso.health.dropped == b.eso.health.dropped == 3
