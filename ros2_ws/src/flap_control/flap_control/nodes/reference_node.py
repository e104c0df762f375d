"""reference_node: task of config/tasks.yaml -> setpoints, computed on the first message (/flap/imu,
/flap/pose or, under sim time, /clock) stamped at or after each control period boundary (data-driven),
stamped with that time. Parameters: control.yaml reference_node (task, control_period_s), `robot`."""
from __future__ import annotations

import sys

from ._base import run_unit_node


def main(argv=None) -> int:
    from flap_msgs_py import contract as C

    from .. import messages as M
    from ..robot_params import load_robot_params
    from ..tasks import make_task
    from ..units import PeriodGate, ReferenceUnit

    gate = {}

    def build(p, e):
        gate['g'] = PeriodGate(p['control_period_s'])
        return ReferenceUnit(p, make_task(p['task']), load_robot_params(e['robot']))

    def on_pose(unit, msg):
        # a held tick (ReferenceUnit: triggered before its due pose) computes when that pose arrives
        return unit.observe_pose(msg) + at(unit, M.stamp_ns(msg.header))

    def on_sensor(unit, msg):
        t = M.stamp_ns(msg.header)
        return unit.observe_time(t) + at(unit, t)

    def on_clock(unit, msg):
        # /clock is reliable: under sim time a lost best-effort IMU sample cannot skip a tick
        t = int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec)
        return unit.observe_time(t) + at(unit, t)

    def at(unit, t):
        return unit.tick(t) if gate['g'].due(t) else []

    held = {'tick': None, 'since': 0.0, 'mark': None}

    def on_wall(unit, wall_s):
        # a tick held for its pose (ReferenceUnit) waits at most pose_wait_wall_s of wall time: under
        # lockstep a lost pose would otherwise stall the graph until the simulator's lockstep timeout.
        # It is released only when no input arrived over one whole timer period after that time: a
        # process that was merely not scheduled runs this timer before the queued pose's callback
        # (rclpy takes timers first), and releasing then would make the result depend on the load.
        if unit.pending_ns is None:
            held['tick'] = None
            return []
        if held['tick'] != unit.pending_ns:
            held['tick'], held['since'], held['mark'] = unit.pending_ns, wall_s, None
            return []
        if wall_s - held['since'] < unit.pose_wait_wall_s:
            return []
        if held['mark'] != unit.inputs_seen:
            held['mark'] = unit.inputs_seen
            return []
        held['tick'] = None
        return unit.release()

    return run_unit_node('reference_node', build, extra=('robot',), argv=argv,
                         hooks={C.POSE.name: on_pose, C.IMU.name: on_sensor, C.CLOCK.name: on_clock},
                         wall_timer=(lambda p: max(1e-3, 0.25 * p['pose_wait_wall_s']), on_wall))


if __name__ == '__main__':
    sys.exit(main())
