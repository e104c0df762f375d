"""Arming and failsafe logic of the bridge, pure Python (no ROS), driven by monotonic time in seconds.

States: DISARMED (at start and after a disarm), ARMED, FAILSAFE (latched). Only ARMED passes the
controllers' commands to the RC channels; the other two send the failsafe pulses (motor stop,
servos neutral). Failsafe triggers, checked on every input and on every TX tick:
  - stale command: no actuator command for command_timeout_s,
  - stale pose: no mocap pose for pose_timeout_s (a mocap dropout),
  - a NaN / non-finite pose (body untracked),
  - the pose outside the geofence box [geofence_min_m, geofence_max_m] (world, m),
  - a serial fault (write error, port unplugged), reported by the TX loop.
FAILSAFE stays latched until an arm request succeeds, which needs a fresh, finite command and pose
inside the box. The TX loop evaluates `output(now)` before each frame, so a trigger reaches the
port within one TX period.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from enum import Enum
from typing import Sequence

DISARMED, ARMED, FAILSAFE = 'disarmed', 'armed', 'failsafe'


class State(str, Enum):
    DISARMED = DISARMED
    ARMED = ARMED
    FAILSAFE = FAILSAFE


@dataclass(frozen=True)
class SafetyConfig:
    """command_timeout_s, pose_timeout_s (s); geofence_min_m / geofence_max_m (world ENU, m)."""

    command_timeout_s: float
    pose_timeout_s: float
    geofence_min_m: tuple[float, float, float]
    geofence_max_m: tuple[float, float, float]

    @classmethod
    def from_dict(cls, d) -> 'SafetyConfig':
        return cls(float(d['command_timeout_s']), float(d['pose_timeout_s']),
                   tuple(float(v) for v in d['geofence_min_m']), tuple(float(v) for v in d['geofence_max_m']))


class Safety:
    """Thread-safe arming state machine. All times are monotonic seconds (time.monotonic())."""

    def __init__(self, config: SafetyConfig):
        self.config = config
        self._lock = threading.Lock()
        self.state = State.DISARMED
        self.reason = 'starts disarmed'
        self.last_command_s: float | None = None
        self.last_pose_s: float | None = None
        self.pose_ok = False
        self.pose_problem = 'no pose yet'
        self.transitions: list[tuple[float, str, str]] = []   # (t_s, state, reason)

    # ---------------------------------------------------------------- inputs
    def on_command(self, t_s: float) -> None:
        """A valid actuator command arrived at t_s."""
        with self._lock:
            self.last_command_s = t_s

    def on_pose(self, t_s: float, position_m: Sequence[float] | None, finite: bool = True) -> None:
        """A mocap frame arrived at t_s; position_m (world, m) or None / finite=False when untracked."""
        with self._lock:
            self.last_pose_s = t_s
            problem = self._pose_problem(position_m, finite)
            self.pose_ok = problem is None
            self.pose_problem = problem or ''
            if problem is not None and self.state == State.ARMED:
                self._set(t_s, State.FAILSAFE, problem)

    def on_fault(self, t_s: float, reason: str) -> None:
        """An output fault (serial write error, unplugged port): failsafe, latched."""
        with self._lock:
            if self.state == State.ARMED:
                self._set(t_s, State.FAILSAFE, reason)

    # ---------------------------------------------------------------- arming
    def arm(self, t_s: float) -> tuple[bool, str]:
        """Arm request: succeeds only with a fresh command and a fresh, finite pose inside the box."""
        with self._lock:
            if self.state == State.ARMED:
                return True, 'already armed'
            problem = self._stale(t_s) or (None if self.pose_ok else self.pose_problem)
            if problem is not None:
                return False, f'arming refused: {problem}'
            self._set(t_s, State.ARMED, 'armed by request')
            return True, 'armed'

    def ready(self, t_s: float) -> str | None:
        """None when an arm request at t_s would succeed, else the reason it would be refused."""
        with self._lock:
            return self._stale(t_s) or (None if self.pose_ok else self.pose_problem)

    def disarm(self, t_s: float, reason: str = 'disarmed by request') -> None:
        with self._lock:
            if self.state != State.DISARMED:
                self._set(t_s, State.DISARMED, reason)

    # ---------------------------------------------------------------- output
    def output(self, t_s: float) -> bool:
        """Check timeouts at t_s; True when commands may pass (ARMED), False for failsafe pulses."""
        with self._lock:
            if self.state == State.ARMED:
                problem = self._stale(t_s)
                if problem is not None:
                    self._set(t_s, State.FAILSAFE, problem)
            return self.state == State.ARMED

    # ---------------------------------------------------------------- helpers
    def _set(self, t_s: float, state: State, reason: str) -> None:
        self.state = state
        self.reason = reason
        self.transitions.append((t_s, state.value, reason))
        del self.transitions[:-100]

    def _stale(self, t_s: float) -> str | None:
        c = self.config
        if self.last_command_s is None:
            return 'no actuator command received'
        if t_s - self.last_command_s > c.command_timeout_s:
            return f'stale command ({t_s - self.last_command_s:.3f} s > {c.command_timeout_s} s)'
        if self.last_pose_s is None:
            return 'no mocap pose received'
        if t_s - self.last_pose_s > c.pose_timeout_s:
            return f'stale pose ({t_s - self.last_pose_s:.3f} s > {c.pose_timeout_s} s)'
        return None

    def _pose_problem(self, p, finite: bool) -> str | None:
        if p is None or not finite or not all(math.isfinite(float(v)) for v in p):
            return 'pose not finite (body untracked)'
        lo, hi = self.config.geofence_min_m, self.config.geofence_max_m
        for axis, v, a, b in zip('xyz', p, lo, hi):
            if not a <= float(v) <= b:
                return f'outside geofence: {axis} = {float(v):.3f} m not in [{a}, {b}] m'
        return None
