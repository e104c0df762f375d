"""filter_node: /flap/imu -> /flap/imu/filtered (docs/model.md 4.1), parameters: control.yaml filter_node."""
from __future__ import annotations

import sys

from .unit_node import quiet_on_stop, run_unit_node


@quiet_on_stop
def main(argv=None) -> int:
    from ..units import FilterUnit
    return run_unit_node('filter_node', lambda p, e: FilterUnit(p), argv=argv)


if __name__ == '__main__':
    sys.exit(main())
