"""attitude_node: /flap/pose + /flap/imu/filtered (or /flap/imu) + /flap/setpoint/attitude ->
/flap/control/torque and the robot's allocation outputs on /flap/actuators/command (docs/model.md 4.3, 4.7).
Parameters: control.yaml attitude_node (controller by name, gains, allocation changes), `robot` (its
config holds the allocation: torque -> actuator commands); `plugin`: a user
controller by dotted name, flap_control.plugin, e.g. `-p plugin:=flap_control.examples.pd_attitude:PdAttitude`)."""
from __future__ import annotations

import sys

from .unit_node import quiet_on_stop, run_unit_node


@quiet_on_stop
def main(argv=None) -> int:
    from ..units import AttitudeUnit
    return run_unit_node('attitude_node', lambda p, e: AttitudeUnit(p, robot=e['robot']), extra=('robot',), argv=argv)


if __name__ == '__main__':
    sys.exit(main())
