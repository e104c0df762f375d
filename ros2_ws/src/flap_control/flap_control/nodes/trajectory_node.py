"""trajectory_node: /flap/odom + /flap/eso/disturbance + /flap/setpoint/position -> /flap/control/thrust,
/flap/setpoint/attitude (tracker) and flap_frequency on /flap/actuators/command (docs/model.md 4.5-4.6).
Parameters: control.yaml trajectory_node, `robot`, `task` (its d_T flight-mode direction)."""
from __future__ import annotations

import sys

from .unit_node import quiet_on_stop, run_unit_node


@quiet_on_stop
def main(argv=None) -> int:
    from ..robot_params import load_robot_params
    from ..tasks import make_task
    from ..units import TrajectoryUnit
    return run_unit_node('trajectory_node',
                         lambda p, e: TrajectoryUnit(p, load_robot_params(e['robot']), make_task(e['task']).d_T),
                         extra=('robot', 'task'), argv=argv)


if __name__ == '__main__':
    sys.exit(main())
