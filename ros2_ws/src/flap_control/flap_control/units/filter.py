"""FilterUnit: /flap/imu -> /flap/imu/filtered (docs/model.md 4.1)."""
from __future__ import annotations

from flap_msgs_py import contract as C

from ..params import FilterParams
from ..rate_filter import RateFilter
from ..records import ImuSample, finite
from .base import WARN, PeriodGate, Unit


class FilterUnit(Unit):
    """Low-passes the body rates; publishes the sample with filtered rates once per publish_period_s
    (its other fields unchanged)."""

    node_name = 'filter_node'

    def __init__(self, p: FilterParams):
        super().__init__()
        self.filter = RateFilter(p.w_n, p.zeta, p.max_gap_s)
        self.gate = PeriodGate(p.publish_period_s)

    def inputs(self):
        return {C.IMU.name: self.on_imu}

    def outputs(self):
        return [C.IMU_FILTERED.name, C.CONTROL_STATUS.name]

    def on_imu(self, s: ImuSample) -> list:
        t = s.t_ns
        x, y, z = s.angular_velocity
        if not finite(x, y, z):
            return self.health.report(t, WARN, 'non-finite angular velocity dropped')
        out = self.health.ok(t)
        fx, fy, fz = self.filter.update(t, x, y, z)
        if self.gate.due(t):
            out.append((C.IMU_FILTERED.name, s._replace(angular_velocity=(fx, fy, fz))))
        return out
