"""FilterUnit: /flap/imu -> /flap/imu/filtered (docs/model.md 4.1)."""
from __future__ import annotations

from flap_msgs_py import contract as C

from ..params import FilterParams
from ..rate_filter import RateFilter
from ..records import ImuSample, finite
from .base import WARN, PeriodGate, Unit


class FilterUnit(Unit):
    """Low-passes the body rates; publishes the sample with filtered rates once per publish_period_s
    (its other fields unchanged). The edge hands it only finite, bounded rates (flap_control.limits);
    should the filter's state still go non-finite, it is reset (the next sample starts it again),
    nothing is published and the reset is reported."""

    node_name = 'filter_node'

    def __init__(self, p: FilterParams):
        super().__init__()
        self.filter = RateFilter(p.w_n, p.zeta, p.max_gap_s, (p.notch_hz,) if p.notch_hz > 0.0 else (), p.notch_q)
        self.gate = PeriodGate(p.publish_period_s)
        self.resets = 0             # times the filter's state went non-finite and was reset

    def inputs(self):
        return {C.IMU.name: self.on_imu}

    def outputs(self):
        return [C.IMU_FILTERED.name, C.CONTROL_STATUS.name]

    def on_imu(self, s: ImuSample) -> list:
        t = s.t_ns
        x, y, z = s.angular_velocity
        fx, fy, fz = self.filter.update(t, x, y, z)
        if not finite(fx, fy, fz):
            self.filter.reset()
            self.resets += 1
            return self.health.report(t, WARN, 'rate filter state non-finite: filter reset')
        out = self.health.ok(t)
        if self.gate.due(t):
            out.append((C.IMU_FILTERED.name, s._replace(angular_velocity=(fx, fy, fz))))
        return out
