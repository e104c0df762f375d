"""sim_node's pacing, free of ROS: when to step, how long to wait, lockstep ticks, the start gate.

The node hands in its clock and a `spin(timeout_s)` callback (one round of its executor); these
classes decide. Pacing modes (scenario.PACING_MODES): 'free' steps as fast as it can, 'realtime'
waits (spinning, so commands are applied as they come) while sim time is ahead of wall time,
'lockstep' waits at every control tick until commands stamped with the tick arrived (for every required name, or any when none is required)
and applies each command at the step its stamp names, so runs are repeatable.
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import Callable

Spin = Callable[[float], None]


class Pacer:
    """mode: 'free' | 'realtime' | 'lockstep'; tick_steps: simulator steps per control tick;
    required: command names every tick must answer (empty: any command stamped with the tick);
    timeout_s: the longest wait for one tick (wall time); clock: wall clock (s)."""

    SPIN_S = 0.02                     # longest executor round while waiting for a tick (s): the round
                                      # ends as soon as a message comes, so this bounds only how often
                                      # the deadline is checked (each round costs ~200 us of CPU)
    MIN_WAIT_S = 0.0001               # realtime: a shorter wait is not spun (s)

    def __init__(self, mode: str, tick_steps: int, required=(), timeout_s: float = 5.0,
                 clock: Callable[[], float] = time.monotonic):
        self.mode = mode
        self.tick_steps = max(1, int(tick_steps))
        self.required = set(n for n in required if n)
        self.timeout_s = float(timeout_s)
        self._clock = clock
        self._answered: dict = {}     # tick stamp (ns) -> names seen
        self._pending: list = []      # lockstep: (stamp, arrival, values) not yet due
        self._arrival = itertools.count()
        self._wall0 = clock()

    @property
    def lockstep(self) -> bool:
        return self.mode == 'lockstep'

    def on_command(self, stamp_ns: int, values: dict) -> dict | None:
        """A command arrived: returns the values to apply now, or None (lockstep: queued until the
        simulation reaches its stamp)."""
        self._answered.setdefault(stamp_ns, set()).update(values)
        if self.lockstep:
            self._pending.append((stamp_ns, next(self._arrival), values))
            return None
        return values

    def due_commands(self, t_ns: int) -> list:
        """The queued commands stamped at or before t_ns, in stamp then arrival order (removed)."""
        self._pending.sort(key=lambda p: (p[0], p[1]))
        n = 0
        while n < len(self._pending) and self._pending[n][0] <= t_ns:
            n += 1
        due, self._pending = [p[2] for p in self._pending[:n]], self._pending[n:]
        return due

    def start(self) -> None:
        """Sim time 0 is now (realtime pacing)."""
        self._wall0 = self._clock()

    def tick_due(self, step_count: int) -> bool:
        """Lockstep: whether the state at this step is a control tick the simulator waits for."""
        return self.lockstep and step_count % self.tick_steps == 0

    def tick_answered(self, t_ns: int) -> bool:
        """Whether the tick at t_ns has its commands (then the answers up to it are forgotten)."""
        got = self._answered.get(t_ns, set())
        if (got and not self.required) or (self.required and self.required <= got):
            for k in [k for k in self._answered if k <= t_ns]:
                del self._answered[k]
            return True
        return False

    def before_step(self, step_count: int, t_ns: int, spin: Spin) -> bool:
        """Before each step: at a lockstep tick, spin until it is answered (False: timed out);
        otherwise one non-blocking spin (realtime: none, wait() spins after the step). True: step on."""
        if not self.tick_due(step_count):
            if self.mode != 'realtime':
                spin(0.0)
            return True
        deadline = self._clock() + self.timeout_s
        while not self.tick_answered(t_ns):
            now = self._clock()
            if now > deadline:
                return False
            spin(min(self.SPIN_S, deadline - now))
        return True

    def wait(self, sim_time_s: float, spin: Spin) -> None:
        """Realtime: spin (commands are taken as they come) until wall time catches up with sim time;
        behind it, one non-blocking spin."""
        if self.mode != 'realtime':
            return
        left = self.sleep_s(sim_time_s)
        if left <= 0.0:
            spin(0.0)
        while left >= self.MIN_WAIT_S:
            spin(left)
            left = self.sleep_s(sim_time_s)

    def lag_s(self, sim_time_s: float) -> float:
        """Realtime: how far sim time is behind wall time (s; negative: ahead). 0 in other modes."""
        if self.mode != 'realtime':
            return 0.0
        return (self._clock() - self._wall0) - sim_time_s

    def sleep_s(self, sim_time_s: float) -> float:
        """Realtime: how long to sleep after a step so that wall time catches up with sim time (s)."""
        if self.mode != 'realtime':
            return 0.0
        return max(0.0, sim_time_s - (self._clock() - self._wall0))


@dataclass(frozen=True)
class SubscriberWait:
    """Wait until `topic` has `count` subscribers; grows: one more when a recorder is in the graph."""
    topic: str
    count: int
    grows: bool


def parse_waits(status_topic: str, status_subscribers: int, entries, is_topic: Callable[[str], bool]) -> list:
    """The start gate's waits: status_subscribers on status_topic, then each 'TOPIC:N' entry ('' skipped).
    Raises ValueError naming a bad entry."""
    waits = [SubscriberWait(status_topic, int(status_subscribers), False)] if status_subscribers > 0 else []
    for entry in entries:
        if not entry:
            continue
        topic, _, n = entry.rpartition(':')
        if not topic or not n.isdigit() or not is_topic(topic):
            raise ValueError(f"parameter wait_for: entry {entry!r} is not 'TOPIC:N' with a contract topic. "
                             "Fix: e.g. '/flap/pose:2'")
        waits.append(SubscriberWait(topic, int(n), True))
    return waits


class StartGate:
    """Before t = 0: wait until every SubscriberWait is met, at most timeout_s. status_topic's wait
    (it is there for the recorder) is dropped after status_wait_s while no recorder is in the graph.
    with_recorder: the recorder, once seen, adds one to every growing wait."""

    def __init__(self, waits: list, timeout_s: float, status_topic: str, status_wait_s: float,
                 with_recorder: bool = False, clock: Callable[[], float] = time.monotonic):
        self.waits = list(waits)
        self.timeout_s = float(timeout_s)
        self.status_topic = status_topic
        self.status_wait_s = float(status_wait_s)
        self.with_recorder = with_recorder
        self.recorder = False
        self._clock = clock
        self._t0 = clock()

    def wanted(self, w: SubscriberWait) -> int:
        return w.count + (1 if w.grows and self.with_recorder and self.recorder else 0)

    def missing(self, count: Callable[[str], int]) -> dict:
        """{topic: 'have/wanted'} of the waits not met."""
        out = {}
        for w in self.waits:
            n = count(w.topic)
            if n < self.wanted(w):
                out[w.topic] = f'{n}/{self.wanted(w)}'
        return out

    def poll(self, count: Callable[[str], int], recorder_present: bool) -> str:
        """'ready', 'wait' or 'timeout' (start anyway); count(topic): its subscribers now;
        recorder_present: a recorder node is in the graph now."""
        self.recorder = self.recorder or recorder_present
        missing = self.missing(count)
        elapsed = self._clock() - self._t0
        if missing and set(missing) == {self.status_topic} and not recorder_present and elapsed >= self.status_wait_s:
            self.waits = [w for w in self.waits if w.topic != self.status_topic]
            missing = {}
        if not missing:
            return 'ready'
        return 'timeout' if elapsed > self.timeout_s else 'wait'
