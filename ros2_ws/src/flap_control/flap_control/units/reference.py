"""ReferenceUnit (the task's setpoints once per control tick) and ReferenceTrigger (when reference_node
ticks it: data-driven on its inputs, plus the wall-time bound on a held tick)."""
from __future__ import annotations

from collections import deque

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import quat_to_rot

from ..params import ReferenceParams
from ..records import ActuatorCommand, ImuSample, PoseSample, Setpoint
from ..robot_params import RobotParams
from ..tasks import Task
from .base import WARN, PeriodGate, Unit

_Z3 = (0.0, 0.0, 0.0)


class ReferenceUnit(Unit):
    """Task (config/tasks.yaml) -> setpoints once per control tick, relative to the first pose.

    Attitude tasks: /flap/setpoint/attitude and the constant hover frequency on /flap/actuators/command
    (docs/model.md 5: attitude tasks fly at f_hover with position uncontrolled). Position tasks:
    /flap/setpoint/position. tick(t_ns) computes at the tick time t_ns (the task clock starts at the
    first valid pose's stamp); each setpoint carries the stamp of the newest pose seen (data_ns).
    The node calls tick on the first sensor message (IMU, /clock or pose) stamped at or after each
    period boundary (ReferenceTrigger); the embedded stack calls it from on_tick.

    Waiting for the due pose (`wait_for_due_pose`): the pose a tick should name is known from the
    pose stream itself: its period (median of the last `pose_period_samples` stamp intervals) and its
    latency (median of now - stamp at arrival, now = the newest IMU/clock/tick stamp seen, from
    observe_time). When the trigger comes before that pose (over DDS an executor may run the IMU or
    /clock callback before a pose callback already in its queue), the tick is held and computed
    when the pose arrives, so it names the same pose as the embedded stack, where the pose always
    comes first. A pose later than `pose_overdue_periods` periods past its due time is not waited
    for (dropout): the held tick then computes with what it has, at the next message or tick, or
    (reference_node) after `pose_wait_wall_s` of wall time without one.
    """

    node_name = 'reference_node'

    def __init__(self, p: ReferenceParams, task: Task, robot: RobotParams):
        super().__init__()
        self.task = task
        self.start_delay_ns = int(p.start_delay_s * 1e9)
        self.f_hover_hz = robot.f_hover_hz
        self.timeout_ns = int(round(p.input_timeout_s * 1e9))
        self.wait_for_due_pose = bool(p.wait_for_due_pose)
        self.overdue_periods = float(p.pose_overdue_periods)
        self.pose_wait_wall_s = float(p.pose_wait_wall_s)
        self._intervals = deque(maxlen=int(p.pose_period_samples))
        self._latencies = deque(maxlen=int(p.pose_period_samples))
        self.t0_ns = None
        self.pose_ns = None
        self.now_ns = None
        self.pending_ns = None          # a tick held for its due pose
        self.held_ticks = 0             # how many ticks waited (introspection, tests)
        self.inputs_seen = 0            # observe_time/observe_pose calls (the node's wall-time release)

    def inputs(self):
        return {C.POSE.name: self.observe_pose}

    def outputs(self):
        kind = [C.SETPOINT_ATTITUDE.name, C.ACTUATOR_COMMAND.name] if self.task.kind == 'attitude' \
            else [C.SETPOINT_POSITION.name]
        return kind + [C.CONTROL_STATUS.name]

    # ---------------------------------------------------------------- inputs
    def observe_time(self, t_ns: int) -> list:
        """The stamp of a non-pose message (IMU, /clock) or of the embedded stack's step. A held
        tick whose pose is now overdue computes (returns its outputs)."""
        self.inputs_seen += 1
        if self.now_ns is None or t_ns > self.now_ns:
            self.now_ns = t_ns
        if self.pending_ns is not None and self.t0_ns is not None and self._overdue(self.pending_ns, t_ns):
            return self._release()
        return []

    def observe_pose(self, s: PoseSample) -> list:
        self.inputs_seen += 1
        stamp = s.t_ns
        if self.pose_ns is not None and stamp > self.pose_ns:
            self._intervals.append(stamp - self.pose_ns)
        if self.now_ns is not None:
            self._latencies.append(max(0, self.now_ns - stamp))
        self.pose_ns = stamp if self.pose_ns is None else max(self.pose_ns, stamp)
        if self.t0_ns is None:
            self.t0_ns = self.pose_ns
            self.task.p0 = np.array(s.position)
            if self.task.kind == 'attitude':
                self.task.R0 = quat_to_rot(s.orientation)
        if self.pending_ns is not None and not self._pose_due(self.pending_ns):
            return self._release()
        return []

    # ---------------------------------------------------------------- the due pose
    def _stream(self):
        """(period, latency) of the pose stream in ns (medians of the recent samples); None until known."""
        if not (self._intervals and self._latencies):
            return None
        i, lat = sorted(self._intervals), sorted(self._latencies)
        return float(i[len(i) // 2]), float(lat[len(lat) // 2])

    def _pose_due(self, t_ns: int) -> bool:
        """True when a newer pose than the newest seen should have arrived by the tick at t_ns."""
        stream = self._stream() if (self.wait_for_due_pose and self.t0_ns is not None) else None
        if stream is None:
            return False
        # the next pose is stamped pose_ns + period and arrives latency later: due if that is by t_ns
        return self.pose_ns + stream[0] + stream[1] <= t_ns and not self._overdue(t_ns, t_ns, stream)

    def _overdue(self, tick_ns: int, now_ns: int, stream=None) -> bool:
        stream = stream or self._stream()
        if stream is None:
            return True
        period, latency = stream
        return (now_ns - (self.pose_ns + period + latency) > self.overdue_periods * period
                or now_ns > tick_ns + self.overdue_periods * period)

    def release(self) -> list:
        """Compute the held tick now, with the newest pose there is ([] when none is held)."""
        return self._release() if self.pending_ns is not None else []

    def _release(self) -> list:
        t, self.pending_ns = self.pending_ns, None
        return self._compute(t)

    # ---------------------------------------------------------------- the tick
    @property
    def started(self) -> bool:
        return self.t0_ns is not None

    def tick(self, t_ns: int) -> list:
        """Setpoints for the control tick at t_ns (ns), now or, when the pose due by then has not
        arrived yet, when it does (see the class docstring; [] until then). Before the first pose
        (mocap latency: the simulator's t = 0 pose arrives 5 ms late) the task's start setpoint is
        published with no pose named, so every tick is answered (the downstream units then hold
        their safe outputs)."""
        out = self._release() if self.pending_ns is not None else []
        self.observe_time(t_ns)
        if self._pose_due(t_ns):
            self.pending_ns = t_ns
            self.held_ticks += 1
            return out
        return out + self._compute(t_ns)

    def _compute(self, t_ns: int) -> list:
        if self.t0_ns is None:
            out = self.health.report(t_ns, WARN, 'no valid pose yet: task not started')
            t_s, d = 0.0, -1
        elif t_ns - self.pose_ns > self.timeout_ns:
            out = self.health.report(t_ns, WARN, 'pose older than input_timeout_s')
        else:
            out = self.health.ok(t_ns)
        if self.t0_ns is not None:
            t_s = max(0.0, (t_ns - self.t0_ns - self.start_delay_ns) * 1e-9)
            d = min(self.pose_ns, t_ns)
        if self.task.kind == 'attitude':
            sp = self.task.attitude(t_s)
            out.append((C.SETPOINT_ATTITUDE.name,
                        Setpoint.build(t_ns, self.task.p0, sp.R_d, _Z3, sp.Omega_d, _Z3, sp.Omega_d_dot, d)))
            out.append((C.ACTUATOR_COMMAND.name, ActuatorCommand(t_ns, {C.JOINT_FLAP_FREQUENCY: self.f_hover_hz})))
        else:
            sp = self.task.position(t_s)
            out.append((C.SETPOINT_POSITION.name,
                        Setpoint.build(t_ns, sp.p_d, np.eye(3), sp.v_d, _Z3, sp.v_d_dot, _Z3, d)))
        return out


class ReferenceTrigger:
    """reference_node's unit: its ReferenceUnit ticked on the first input (pose, IMU, /clock) stamped
    at or after each control period boundary and, for a tick held for its pose, after
    pose_wait_wall_s of wall time without any input (on_wall, called from a steady-clock timer).
    It has a unit's interface (inputs, outputs, health), so the node wraps it like any unit.

    The wall-time release: under lockstep a lost pose would otherwise stall the graph until the
    simulator's lockstep timeout. A held tick is released only when no input arrived over one whole
    timer period after that time: a process that was merely not scheduled runs the timer before the
    queued pose's callback (rclpy takes timers first), and releasing then would make the result
    depend on the load. Each method returns the unit's outputs [(topic, record)].
    """

    def __init__(self, unit: ReferenceUnit, control_period_s: float):
        self.unit = unit
        self.gate = PeriodGate(control_period_s)
        self.held_tick_ns = None        # the held tick the wall clock is timing
        self.held_since_s = 0.0         # wall time it was first seen held
        self.inputs_mark = None         # unit.inputs_seen when the wait ran out
        self.node_name = unit.node_name
        self.health = unit.health

    def inputs(self) -> dict:
        return {C.POSE.name: self.on_pose, C.IMU.name: self.on_imu, C.CLOCK.name: self.on_time}

    def outputs(self) -> list:
        return self.unit.outputs()

    def on_bad_input(self, topic: str, t_ns: int, why: str) -> list:
        """A dropped sensor message still tells the time, as in the embedded stack, which ticks on
        the step's time whatever the samples hold; an IMU sample is only a clock to the reference
        (its drop is the filter's to report)."""
        if topic == C.IMU.name:
            return self.on_time(t_ns)
        out = self.unit.on_bad_input(topic, t_ns, why)
        return out + self.on_time(t_ns) if topic == C.POSE.name else out

    def wall_period_s(self) -> float:
        """The timer period on_wall wants: a quarter of the wait bound (at least 1 ms)."""
        return max(1e-3, 0.25 * self.unit.pose_wait_wall_s)

    def on_pose(self, s: PoseSample) -> list:
        # a held tick (ReferenceUnit: triggered before its due pose) computes when that pose arrives
        return self.unit.observe_pose(s) + self._at(s.t_ns)

    def on_imu(self, s: ImuSample) -> list:
        return self.on_time(s.t_ns)

    def on_time(self, t_ns: int) -> list:
        """The stamp of an IMU sample or of /clock (reliable: under sim time a lost best-effort IMU
        sample cannot skip a tick)."""
        return self.unit.observe_time(t_ns) + self._at(t_ns)

    def _at(self, t_ns: int) -> list:
        return self.unit.tick(t_ns) if self.gate.due(t_ns) else []

    def on_wall(self, wall_s: float) -> list:
        unit = self.unit
        if unit.pending_ns is None:
            self.held_tick_ns = None
            return []
        if self.held_tick_ns != unit.pending_ns:
            self.held_tick_ns, self.held_since_s, self.inputs_mark = unit.pending_ns, wall_s, None
            return []
        if wall_s - self.held_since_s < unit.pose_wait_wall_s:
            return []
        if self.inputs_mark != unit.inputs_seen:
            self.inputs_mark = unit.inputs_seen
            return []
        self.held_tick_ns = None
        return unit.release()
