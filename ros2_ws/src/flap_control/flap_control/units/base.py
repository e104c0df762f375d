"""What every unit shares: the period gate, health reporting, the input/output declaration and the
tick logic of the units that compute once per setpoint (trajectory, attitude)."""
from __future__ import annotations

from flap_msgs_py import contract as C

from ..records import HealthStatus, Setpoint

OK, WARN, ERROR = 0, 1, 2


class PeriodGate:
    """True once per period: at the first stamp at or after each multiple of period_ns (0: always).
    The first boundary is the first multiple at or after the first stamp seen (a stream starting at
    t = 0 ticks at 0; one starting at 1 ms first ticks at 10 ms), so the ROS nodes and the embedded
    stack tick at the same times."""

    __slots__ = ('period_ns', 'next_ns')

    def __init__(self, period_s: float):
        self.period_ns = int(round(period_s * 1e9))
        self.next_ns = None

    def due(self, t_ns: int) -> bool:
        if self.period_ns <= 0:
            return True
        if self.next_ns is None:
            self.next_ns = -(-t_ns // self.period_ns) * self.period_ns
        if t_ns >= self.next_ns:
            self.next_ns = (t_ns // self.period_ns + 1) * self.period_ns
            return True
        return False


class Health:
    """Remembers the last reported state; returns a HealthStatus record only when it changes.

    dropped counts the inputs the unit dropped (drop()); once there are any, every status carries
    the count as its 'dropped' value, so the one that reports a reason, and the OK after it, say how
    many inputs it cost so far."""

    def __init__(self, node: str):
        self.node = node
        self.state = (OK, 'ok')
        self.events = 0
        self.last_message = ''
        self.dropped = 0

    def report(self, t_ns: int, level: int, message: str) -> list:
        if (level, message) == self.state:
            return []
        self.state = (level, message)
        self.events += 1
        self.last_message = message
        values = (('dropped', str(self.dropped)),) if self.dropped else ()
        return [(C.CONTROL_STATUS.name, HealthStatus(int(t_ns), self.node, level, message, values))]

    def drop(self, t_ns: int, what: str, why: str) -> list:
        """An input dropped (counted): a WARN '<what> dropped: <why>' when that is news."""
        self.dropped += 1
        return self.report(t_ns, WARN, f'{what} dropped: {why}')

    def ok(self, t_ns: int) -> list:
        """Back to OK (a status only if it was not)."""
        return self.report(t_ns, OK, 'ok') if self.state[0] else []


class Unit:
    """A node's logic: inputs() = {topic: handler(record) -> [(topic, record)]}, outputs() = its topics.

    An input the edge cannot turn into a record, or one that is no measurement (non-finite or
    beyond config/control.yaml's input_limits: flap_control.messages.from_msg raised ValueError),
    goes to on_bad_input instead: it is dropped, counted and reported (Health.drop)."""

    node_name = ''

    def __init__(self):
        self.health = Health(self.node_name)

    def inputs(self) -> dict:
        return {}

    def outputs(self) -> list:
        return [C.CONTROL_STATUS.name]

    def on_bad_input(self, topic: str, t_ns: int, why: str) -> list:
        return self.health.drop(t_ns, topic, why)


class TickUnit(Unit):
    """A unit that computes once per setpoint, when its other inputs are new enough (units/__init__).

    The setpoint for tick t waits (pending) until `_ready` holds; a newer setpoint forces the pending
    one out with whatever is there (the staleness check then decides)."""

    setpoint_topic = ''

    def __init__(self, control_period_s: float, input_timeout_s: float):
        super().__init__()
        self.period_ns = int(round(control_period_s * 1e9))
        self.timeout_ns = int(round(input_timeout_s * 1e9))
        self.pending: Setpoint | None = None
        self.last_tick_ns = None

    def on_setpoint(self, sp: Setpoint) -> list:
        out = self._fire() if self.pending is not None else []
        self.pending = sp
        return out + self._try_fire()

    def on_bad_input(self, topic: str, t_ns: int, why: str) -> list:
        """A dropped setpoint still answers its tick, with the safe outputs."""
        if topic != self.setpoint_topic:
            return super().on_bad_input(topic, t_ns, why)
        out = self._fire() if self.pending is not None else []
        self.pending = None
        self.health.dropped += 1
        return out + self._safe(t_ns, f'setpoint dropped: {why}')

    def _try_fire(self) -> list:
        if self.pending is not None and self._ready(self.pending):
            return self._fire()
        return []

    def _dt_s(self, t: int) -> float:
        dt_ns = self.period_ns if self.last_tick_ns is None else max(0, t - self.last_tick_ns)
        self.last_tick_ns = t
        return dt_ns * 1e-9

    def _ready(self, sp: Setpoint) -> bool:
        raise NotImplementedError

    def _fire(self) -> list:
        raise NotImplementedError

    def _safe(self, t_ns: int, why: str) -> list:
        raise NotImplementedError
