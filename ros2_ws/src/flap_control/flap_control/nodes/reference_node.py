"""reference_node: task of config/tasks.yaml -> setpoints, computed on the first message (/flap/imu,
/flap/pose or, under sim time, /clock) stamped at or after each control period boundary (data-driven),
stamped with that time; a tick held for its pose is bounded in wall time (units.ReferenceTrigger).
Parameters: control.yaml reference_node (task, control_period_s), `robot`."""
from __future__ import annotations

import sys

from .unit_node import quiet_on_stop, run_unit_node


@quiet_on_stop
def main(argv=None) -> int:
    from ..robot_params import load_robot_params
    from ..tasks import make_task
    from ..units import ReferenceTrigger, ReferenceUnit

    def build(p, e):
        unit = ReferenceUnit(p, make_task(p.task), load_robot_params(e['robot']))
        return ReferenceTrigger(unit, p.control_period_s)

    return run_unit_node('reference_node', build, extra=('robot',), argv=argv,
                         wall_timer=(lambda t: t.wall_period_s(), lambda t, wall_s: t.on_wall(wall_s)))


if __name__ == '__main__':
    sys.exit(main())
