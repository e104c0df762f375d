"""eso_node: /flap/pose (+ /flap/control/thrust) -> /flap/odom, /flap/eso/disturbance (docs/model.md 4.4).
Parameters: control.yaml eso_node, plus `robot` (robot config name/path: mass, gravity)."""
from __future__ import annotations

import sys

from .unit_node import quiet_on_stop, run_unit_node


@quiet_on_stop
def main(argv=None) -> int:
    from ..robot_params import load_robot_params
    from ..units import EsoUnit
    return run_unit_node('eso_node', lambda p, e: EsoUnit(p, load_robot_params(e['robot'])),
                         extra=('robot',), argv=argv)


if __name__ == '__main__':
    sys.exit(main())
