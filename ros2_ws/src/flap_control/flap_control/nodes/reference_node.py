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
        unit.observe_pose(msg)
        return on_sensor(unit, msg)

    def on_sensor(unit, msg):
        return at(unit, M.stamp_ns(msg.header))

    def on_clock(unit, msg):
        # /clock is reliable: under sim time a lost best-effort IMU sample cannot skip a tick
        return at(unit, int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec))

    def at(unit, t):
        return unit.tick(t) if gate['g'].due(t) else []

    return run_unit_node('reference_node', build, extra=('robot',), argv=argv,
                         hooks={C.POSE.name: on_pose, C.IMU.name: on_sensor, C.CLOCK.name: on_clock})


if __name__ == '__main__':
    sys.exit(main())
