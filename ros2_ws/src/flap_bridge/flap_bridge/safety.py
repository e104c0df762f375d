"""Arming and failsafe logic of the bridge, pure Python (no ROS).

States: DISARMED (at start and after a disarm), ARMED, FAILSAFE (latched). Only ARMED passes the
controllers' commands to the RC channels; the other two send the failsafe pulses (motor stop,
servos neutral). Failsafe triggers, checked on every input and on every TX tick:
  - stale command, per joint: every joint the channel map drives (`joints`) must have had a fresh
    sample within command_timeout_s (a stream holding only some joints, or a NaN / rejected value
    for one, leaves that joint stale),
  - stale pose: no fresh mocap pose for pose_timeout_s (a mocap dropout),
  - a NaN / non-finite pose (body untracked),
  - the pose outside the geofence box [geofence_min_m, geofence_max_m] (world, m),
  - the safety clock running backwards (checked on the TX ticks),
  - a fault: serial write error, port unplugged (TX loop), an out-of-band command (BridgeCore).

Freshness of an input stream (`Stream`: the pose, each joint) needs both
  - its own source stamp strictly newer than the newest one accepted so far (a frozen stream
    repeating one stamped sample, or stamps running backwards, never refreshes it; while not armed
    an older stamp starts a new baseline, so a restarted source can be armed on again), and
  - its last fresh sample within the timeout on BOTH clocks: `wall_s` (time.monotonic, always)
    and `t_s` (the safety clock: the same monotonic time, or the ROS clock under use_sim_time). A
    stopped or reset sim clock thus cannot hide a stream that stopped in wall time.
FAILSAFE stays latched until an arm request succeeds, which needs every stream fresh and a finite
pose inside the box. The TX loop evaluates `output(t, wall)` before each frame, so a trigger reaches
the port within one TX period.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from enum import Enum
from typing import Iterable, Sequence

DISARMED, ARMED, FAILSAFE = 'disarmed', 'armed', 'failsafe'


class State(str, Enum):
    DISARMED = DISARMED
    ARMED = ARMED
    FAILSAFE = FAILSAFE


@dataclass(frozen=True)
class SafetyConfig:
    """command_timeout_s, pose_timeout_s (s); geofence_min_m / geofence_max_m (world ENU, m);
    command_abs_max: joint values with a larger magnitude are treated like NaN (joint units)."""

    command_timeout_s: float
    pose_timeout_s: float
    geofence_min_m: tuple[float, float, float]
    geofence_max_m: tuple[float, float, float]
    command_abs_max: float = math.inf

    @classmethod
    def from_dict(cls, d) -> 'SafetyConfig':
        return cls(float(d['command_timeout_s']), float(d['pose_timeout_s']),
                   tuple(float(v) for v in d['geofence_min_m']), tuple(float(v) for v in d['geofence_max_m']),
                   float(d['command_abs_max']))


class Stream:
    """Freshness of one input: newest accepted source stamp, and when (both clocks) it came."""

    def __init__(self, name: str):
        self.name = name
        self.stamp_s: float | None = None
        self.rx_s: float | None = None          # safety clock at the last fresh sample
        self.rx_wall_s: float | None = None     # time.monotonic at the last fresh sample
        self.rejected = 0                       # samples with a frozen / backwards stamp

    def offer(self, stamp_s: float, t_s: float, wall_s: float, armed: bool) -> bool:
        """A sample stamped stamp_s (source time, s) arrived; True when it is fresh (stamp advanced)."""
        if self.stamp_s is None or stamp_s > self.stamp_s:
            self.stamp_s, self.rx_s, self.rx_wall_s = stamp_s, t_s, wall_s
            return True
        self.rejected += 1
        if not armed and stamp_s < self.stamp_s:
            self.stamp_s = stamp_s                  # new baseline (source restarted); not fresh yet
        return False

    def problem(self, t_s: float, wall_s: float, timeout_s: float) -> str | None:
        if self.rx_s is None:
            return f'no fresh {self.name} received'
        age = max(t_s - self.rx_s, wall_s - self.rx_wall_s)
        if age > timeout_s:
            return f'stale {self.name} ({age:.3f} s > {timeout_s} s; frozen or backwards stamps count as stale)'
        return None


class Safety:
    """Thread-safe arming state machine. t_s: the safety clock (s); wall_s: time.monotonic() (s),
    taken when omitted. joints: the joint names that must all be fresh (the channel map's)."""

    def __init__(self, config: SafetyConfig, joints: Iterable[str] = ()):
        self.config = config
        self._lock = threading.Lock()
        self.state = State.DISARMED
        self.reason = 'starts disarmed'
        self.joints = {j: Stream(f'command {j!r}') for j in joints}
        self.pose = Stream('mocap pose')
        self.pose_ok = False
        self.pose_problem = 'no pose yet'
        self._last_tick_s: float | None = None
        self.transitions: list[tuple[float, str, str]] = []   # (t_s, state, reason)

    @property
    def last_pose_s(self) -> float | None:
        """Safety-clock time of the newest fresh pose."""
        return self.pose.rx_s

    # ---------------------------------------------------------------- inputs
    def on_command(self, t_s: float, joints: Iterable[str], stamp_s: float, wall_s: float | None = None) -> list[str]:
        """Valid values for `joints`, stamped stamp_s, arrived at t_s. Returns the joints whose stamp
        did not advance (their values must not be used)."""
        wall_s = time.monotonic() if wall_s is None else wall_s
        with self._lock:
            armed = self.state == State.ARMED
            return [j for j in joints if j in self.joints and not self.joints[j].offer(stamp_s, t_s, wall_s, armed)]

    def on_pose(self, t_s: float, position_m: Sequence[float] | None, finite: bool = True,
                stamp_s: float | None = None, wall_s: float | None = None) -> bool:
        """A mocap frame stamped stamp_s (source time; None: t_s) arrived at t_s; position_m (world, m)
        or None / finite=False when untracked. Returns whether it was fresh."""
        wall_s = time.monotonic() if wall_s is None else wall_s
        with self._lock:
            fresh = self.pose.offer(t_s if stamp_s is None else stamp_s, t_s, wall_s, self.state == State.ARMED)
            if not fresh:
                return False
            problem = self._pose_problem(position_m, finite)
            self.pose_ok = problem is None
            self.pose_problem = problem or ''
            if problem is not None and self.state == State.ARMED:
                self._set(t_s, State.FAILSAFE, problem)
            return True

    def on_fault(self, t_s: float, reason: str) -> None:
        """An output or input fault (serial error, out-of-band command): failsafe, latched."""
        with self._lock:
            if self.state == State.ARMED:
                self._set(t_s, State.FAILSAFE, reason)

    # ---------------------------------------------------------------- arming
    def arm(self, t_s: float, wall_s: float | None = None) -> tuple[bool, str]:
        """Arm request: succeeds only with every stream fresh and a finite pose inside the box."""
        wall_s = time.monotonic() if wall_s is None else wall_s
        with self._lock:
            if self.state == State.ARMED:
                return True, 'already armed'
            problem = self._problem(t_s, wall_s)
            if problem is not None:
                return False, f'arming refused: {problem}'
            self._set(t_s, State.ARMED, 'armed by request')
            return True, 'armed'

    def ready(self, t_s: float, wall_s: float | None = None) -> str | None:
        """None when an arm request at t_s would succeed, else the reason it would be refused."""
        wall_s = time.monotonic() if wall_s is None else wall_s
        with self._lock:
            return self._problem(t_s, wall_s)

    def disarm(self, t_s: float, reason: str = 'disarmed by request') -> None:
        with self._lock:
            if self.state != State.DISARMED:
                self._set(t_s, State.DISARMED, reason)

    # ---------------------------------------------------------------- output
    def output(self, t_s: float, wall_s: float | None = None) -> bool:
        """Check timeouts and the clock at t_s; True when commands may pass (ARMED), False for
        failsafe pulses. Called by one thread (the TX loop): successive t_s must not decrease."""
        wall_s = time.monotonic() if wall_s is None else wall_s
        with self._lock:
            last, self._last_tick_s = self._last_tick_s, t_s
            if self.state == State.ARMED:
                problem = self._problem(t_s, wall_s)
                if last is not None and t_s < last:
                    problem = f'safety clock ran backwards ({t_s:.3f} s after {last:.3f} s)'
                if problem is not None:
                    self._set(t_s, State.FAILSAFE, problem)
            return self.state == State.ARMED

    # ---------------------------------------------------------------- helpers
    def _set(self, t_s: float, state: State, reason: str) -> None:
        self.state = state
        self.reason = reason
        self.transitions.append((t_s, state.value, reason))
        del self.transitions[:-100]

    def _problem(self, t_s: float, wall_s: float) -> str | None:
        c = self.config
        for stream in self.joints.values():
            problem = stream.problem(t_s, wall_s, c.command_timeout_s)
            if problem is not None:
                return problem
        return self.pose.problem(t_s, wall_s, c.pose_timeout_s) or (None if self.pose_ok else self.pose_problem)

    def _pose_problem(self, p, finite: bool) -> str | None:
        if p is None or not finite or not all(math.isfinite(float(v)) for v in p):
            return 'pose not finite (body untracked)'
        lo, hi = self.config.geofence_min_m, self.config.geofence_max_m
        for axis, v, a, b in zip('xyz', p, lo, hi):
            if not a <= float(v) <= b:
                return f'outside geofence: {axis} = {float(v):.3f} m not in [{a}, {b}] m'
        return None
