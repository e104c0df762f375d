"""The units compute the same whatever order their inputs arrive in (what makes the ROS graph equal
the embedded stack): the reference holds a tick triggered before its due pose, the ESO applies each
thrust command from its stamp."""
from __future__ import annotations

import numpy as np

from flap_msgs_py import contract as C
from flap_control.params import eso_params, load_all, reference_params
from flap_control.records import PoseSample, StampedVector
from flap_control.robot_params import load_robot_params
from flap_control.tasks import make_task
from flap_control.units import EsoUnit, ReferenceUnit

MS = 1_000_000


def _pose(stamp_ns: int, z: float = 1.5) -> PoseSample:
    return PoseSample(stamp_ns, C.FRAME_WORLD, (0.0, 0.0, z), (0.0, 0.0, 0.0, 1.0))


def _thrust(stamp_ns: int, u) -> StampedVector:
    return StampedVector(stamp_ns, C.FRAME_WORLD, tuple(u))


def _reference():
    p = reference_params(load_all()['reference_node'])
    return ReferenceUnit(p, make_task('hover'), load_robot_params('default'))


def _named_pose(out) -> int:
    sp = [msg for topic, msg in out if topic == C.SETPOINT_POSITION.name]
    assert len(sp) == 1, out
    return sp[0].data_ns


def test_reference_holds_a_tick_triggered_before_its_due_pose_and_names_that_pose():
    ref = _reference()
    for t in (0, 5, 10, 15, 20, 25, 30, 35):             # poses stamped t - 5 arrive at t (t = 5, 15, ...)
        ref.observe_time(t * MS)
        if t % 10 == 5:
            ref.observe_pose(_pose((t - 5) * MS))
        elif t:
            ref.tick(t * MS)
    # embedded order at 40 ms: the pose stamped 30 arrived at 35, the tick at 40 names it
    ref.observe_time(40 * MS)
    assert _named_pose(ref.tick(40 * MS)) == 30 * MS
    # DDS order at 50 ms: the tick's trigger comes before the pose that arrived at 45: held, then named
    ref.observe_time(50 * MS)
    assert ref.tick(50 * MS) == [] and ref.pending_ns == 50 * MS
    out = ref.observe_pose(_pose(40 * MS))
    assert _named_pose(out) == 40 * MS and ref.pending_ns is None and ref.held_ticks == 1


def test_reference_does_not_wait_for_an_overdue_pose():
    ref = _reference()
    for t in range(5, 36, 10):                         # poses stamped 0..30 arrive 5 ms late
        ref.observe_time(t * MS)
        ref.observe_pose(_pose((t - 5) * MS))
    ref.observe_time(40 * MS)
    assert _named_pose(ref.tick(40 * MS)) == 30 * MS   # the pose stamped 40 is due at 45: not yet
    ref.observe_time(50 * MS)
    assert ref.tick(50 * MS) == [] and ref.pending_ns == 50 * MS   # it is due by 50: held
    # it never comes (dropout): the next IMU sample past the overdue bound computes the held tick
    out = []
    for t in range(51, 70):
        out = ref.observe_time(t * MS)
        if out:
            break
    assert _named_pose(out) == 30 * MS and ref.pending_ns is None and t <= 60
    # a lost stream is not waited for at all
    ref.observe_time(100 * MS)
    assert _named_pose(ref.tick(100 * MS)) == 30 * MS


def test_eso_result_does_not_depend_on_the_order_of_thrust_and_pose():
    p, robot = eso_params(load_all()['eso_node']), load_robot_params('default')
    rng = np.random.default_rng(3)
    poses = [(t * 10 * MS, 1.5 + 0.01 * rng.standard_normal()) for t in range(30)]
    thrusts = [(t * 10 * MS, (0.1 * rng.standard_normal(), 0.0, 9.81 + rng.standard_normal())) for t in range(30)]
    states = []
    for thrust_first in (True, False):
        u = EsoUnit(p, robot)
        for (tp, z), (tt, th) in zip(poses, thrusts):
            if thrust_first:
                u.on_thrust(_thrust(tt, th))
                u.on_pose(_pose(tp, z))
            else:
                u.on_pose(_pose(tp, z))
                u.on_thrust(_thrust(tt, th))
        states.append(np.array(u.eso.p_o + u.eso.v_o + u.eso.z))
    assert np.array_equal(states[0], states[1]), states
    assert np.abs(states[0][3:6]).max() > 0.0          # it did integrate something
