"""ReferenceTrigger (reference_node's tick and hold state) without rclpy: ticks once per period on
its inputs, and releases a tick held for its pose only after the wall-time bound with no input."""
from __future__ import annotations

from flap_msgs_py import contract as C

from flap_control.params import load_all, reference_params
from flap_control.records import ImuSample, PoseSample
from flap_control.robot_params import load_robot_params
from flap_control.tasks import make_task
from flap_control.units import ReferenceTrigger, ReferenceUnit

MS = 1_000_000
Z3 = (0.0, 0.0, 0.0)


def _trigger():
    p = reference_params(load_all()['reference_node'])
    return ReferenceTrigger(ReferenceUnit(p, make_task('hover'), load_robot_params('default')), p.control_period_s)


def _pose(t_ns):
    return PoseSample(t_ns, C.FRAME_WORLD, (0.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0))


def _imu(t_ns):
    return ImuSample(t_ns, C.FRAME_IMU, (0.0, 0.0, 0.0, 1.0), Z3, Z3)


def _setpoints(out):
    return [r for topic, r in out if topic == C.SETPOINT_POSITION.name]


def _stream(trig, until_ms):
    """1 kHz IMU, poses stamped every 10 ms arriving 5 ms late; returns the setpoints' tick times."""
    ticks = []
    for t in range(0, until_ms + 1):
        if t % 10 == 5:
            ticks += [s.t_ns for s in _setpoints(trig.on_pose(_pose((t - 5) * MS)))]
        ticks += [s.t_ns for s in _setpoints(trig.inputs()[C.IMU.name](_imu(t * MS)))]
    return ticks


def test_trigger_ticks_once_per_period_on_its_inputs():
    trig = _trigger()
    assert set(trig.inputs()) == {C.POSE.name, C.IMU.name, C.CLOCK.name}
    ticks = _stream(trig, 100)
    assert ticks == [t * MS for t in range(0, 101, 10)]
    assert trig.on_time(100 * MS) == []                          # the same period again: no tick


def test_held_tick_is_released_by_wall_time_only_after_a_quiet_timer_period():
    trig = _trigger()
    unit = trig.unit
    _stream(trig, 99)                                            # learns the pose period and latency
    assert _setpoints(trig.on_time(110 * MS)) == [] and unit.pending_ns == 110 * MS   # its pose is due: held
    wait = unit.pose_wait_wall_s
    assert trig.on_wall(0.0) == []                               # starts timing the held tick
    assert trig.on_wall(wait * 0.5) == []                        # not yet waited long enough
    assert trig.on_wall(wait) == []                              # waited: marks the inputs seen so far
    trig.unit.observe_time(110 * MS)                             # an input arrived meanwhile: not quiet
    assert trig.on_wall(wait * 1.25) == []
    out = trig.on_wall(wait * 1.5)                               # one quiet timer period: released
    sp = _setpoints(out)
    assert len(sp) == 1 and sp[0].t_ns == 110 * MS and sp[0].data_ns == 90 * MS
    assert unit.pending_ns is None and trig.on_wall(wait * 2.0) == []
