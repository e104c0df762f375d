"""The control nodes' logic as plain objects ("units"): messages in, messages out, no rclpy.

Each ROS node (flap_control/nodes/*) wraps exactly one unit, and the embedded ControlStack
(flap_control/stack.py) wires the same units together in one process, so the ROS graph, the embedded
runner and replay compute the same thing. A unit declares its inputs ({topic: handler(msg)}) and
outputs; a handler returns the [(topic, msg)] it publishes in answer.

Data-driven ticks: a unit that computes once per control tick does so when the message that closes
the tick has arrived: the reference on the first sensor message (IMU or pose) stamped at or after
each period boundary (ReferenceUnit.tick, stamped with that time t); the trajectory unit once it
holds the tick's position setpoint AND odometry/disturbance at least as new as the pose the setpoint
names (data_ns, carried in the setpoint); the attitude unit once it holds the tick's attitude
setpoint AND rates stamped at or after t AND that pose. Mocap arrives late (latency), so the pose a
tick acts on is older than t; naming it makes the result independent of the order in which DDS
delivers the messages (lockstep, sim time and the robot alike). Commands are stamped t.

Guards: a NaN input is dropped (the last good value stays) and a tick whose inputs are older than
input_timeout_s (or missing) publishes safe outputs instead (trajectory: the last good attitude
setpoint and frequency, else upright at hover frequency; attitude: zero torque, neutral biases and
rudder). Every change of health is published once on /flap/control/status (and logged by the node).
Nothing here subscribes to a sim-only topic (contract.SIM_ONLY_TOPICS).
"""
from __future__ import annotations

import copy
import math

import numpy as np
from geometry_msgs.msg import Vector3

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import quat_to_rot

from . import messages as M
from .allocation import Allocation
from .attitude import make_attitude_controller
from .desired_attitude import DesiredAttitude
from .eso import ExtendedStateObserver
from .params import allocation_gains, attitude_gains
from .rate_filter import RateFilter
from .robot_params import RobotParams
from .tasks import Task
from .thrust import ThrustToFrequency
from .tracker import DifferentialTracker
from .trajectory import make_trajectory_controller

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
    """Remembers the last reported state; returns a status message only when it changes."""

    def __init__(self, node: str):
        self.node = node
        self.state = (OK, 'ok')
        self.events = 0
        self.last_message = ''

    def report(self, t_ns: int, level: int, message: str) -> list:
        if (level, message) == self.state:
            return []
        self.state = (level, message)
        self.events += 1
        self.last_message = message
        return [(C.CONTROL_STATUS.name, M.status_msg(t_ns, self.node, level, message))]


class Unit:
    node_name = ''

    def __init__(self):
        self.health = Health(self.node_name)

    def inputs(self) -> dict:
        return {}

    def outputs(self) -> list:
        return [C.CONTROL_STATUS.name]


# ---------------------------------------------------------------- rate filter
class FilterUnit(Unit):
    """/flap/imu -> /flap/imu/filtered (MODEL.md 4.1), published once per publish_period_s."""

    node_name = 'filter_node'

    def __init__(self, p: dict):
        super().__init__()
        self.filter = RateFilter(p['w_n'], p['zeta'], p['max_gap_s'])
        self.gate = PeriodGate(p['publish_period_s'])

    def inputs(self):
        return {C.IMU.name: self.on_imu}

    def outputs(self):
        return [C.IMU_FILTERED.name, C.CONTROL_STATUS.name]

    def on_imu(self, msg) -> list:
        t = M.stamp_ns(msg.header)
        w = msg.angular_velocity
        x, y, z = w.x, w.y, w.z
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            return self.health.report(t, WARN, 'non-finite angular velocity dropped')
        out = self.health.report(t, OK, 'ok') if self.health.state[0] else []
        fx, fy, fz = self.filter.update(t, x, y, z)
        if self.gate.due(t):
            # the input's other fields are shared, not copied: messages are never mutated after publishing
            f = copy.copy(msg)
            f.angular_velocity = Vector3(x=fx, y=fy, z=fz)
            out.append((C.IMU_FILTERED.name, f))
        return out


# ---------------------------------------------------------------- ESO
class EsoUnit(Unit):
    """/flap/pose (+ /flap/control/thrust) -> /flap/odom, /flap/eso/disturbance (MODEL.md 4.4).

    The thrust command u_t acts on the robot from its stamp on, so the interval between two poses
    (s_prev, s] is integrated with the newest command stamped at or before s_prev, whatever order
    the messages arrived in (over DDS a pose callback may run before a thrust command already
    queued: the result would depend on the executor). Commands are kept by stamp (the last few).
    """

    node_name = 'eso_node'
    KEPT_COMMANDS = 16          # thrust commands kept by stamp (a few control periods)

    def __init__(self, p: dict, robot: RobotParams):
        super().__init__()
        self.eso = ExtendedStateObserver(p['G_p'], p['G_v'], p['G_z'], p['rho_e'], robot.mass_kg, robot.g_m_s2,
                                         p['max_gap_s'], p['max_dt_s'], p['step_s'])
        self.gate = PeriodGate(p['publish_period_s'])
        self.timeout_ns = int(p['input_timeout_s'] * 1e9)
        self.hover = (0.0, 0.0, robot.g_m_s2)
        self.commands: list = []           # (stamp_ns, (ux, uy, uz)), sorted by stamp

    def inputs(self):
        return {C.POSE.name: self.on_pose, C.THRUST_COMMAND.name: self.on_thrust}

    def outputs(self):
        return [C.ODOM.name, C.ESO_DISTURBANCE.name, C.CONTROL_STATUS.name]

    def on_thrust(self, msg) -> list:
        v = msg.vector
        if math.isfinite(v.x) and math.isfinite(v.y) and math.isfinite(v.z):
            t = M.stamp_ns(msg.header)
            self.commands.append((t, (v.x, v.y, v.z)))
            if len(self.commands) > 1 and self.commands[-2][0] > t:
                self.commands.sort(key=lambda c: c[0])
            del self.commands[:-self.KEPT_COMMANDS]
        return []

    def _input_at(self, t_ns: int):
        """The command in effect at t_ns: the newest stamped at or before it (None: none yet)."""
        for stamp, u in reversed(self.commands):
            if stamp <= t_ns:
                return stamp, u
        return None

    def on_pose(self, msg) -> list:
        t = M.stamp_ns(msg.header)
        pp = msg.pose.position
        q = msg.pose.orientation
        if not (math.isfinite(pp.x) and math.isfinite(pp.y) and math.isfinite(pp.z)
                and math.isfinite(q.x) and math.isfinite(q.y) and math.isfinite(q.z) and math.isfinite(q.w)):
            return self.health.report(t, WARN, 'non-finite pose dropped')
        out = self.health.report(t, OK, 'ok') if self.health.state[0] else []
        start = self.eso.time_ns if self.eso.initialised else t
        cmd = self._input_at(start)
        if cmd is None or start - cmd[0] > self.timeout_ns:
            self.eso.set_input(self.hover)      # no command in effect (or a stale one): assume hover thrust
        else:
            self.eso.set_input(cmd[1])
        po, vo, z = self.eso.update(t, pp.x, pp.y, pp.z)
        if self.gate.due(t):
            out.append((C.ODOM.name, M.odometry(t, po, vo, (q.x, q.y, q.z, q.w))))
            out.append((C.ESO_DISTURBANCE.name, M.vector3_stamped(t, C.FRAME_WORLD, z)))
        return out


# ---------------------------------------------------------------- reference
class ReferenceUnit(Unit):
    """Task (config/tasks.yaml) -> setpoints once per control tick, relative to the first pose.

    Attitude tasks: /flap/setpoint/attitude and the constant hover frequency on /flap/actuators/command
    (MODEL.md 5: attitude tasks fly at f_hover with position uncontrolled). Position tasks:
    /flap/setpoint/position. tick(t_ns) computes at the tick time t_ns (the task clock starts at the
    first valid pose's stamp); each setpoint carries the stamp of the newest pose seen (data_ns).
    The node calls tick on the first sensor message (IMU, /clock or pose) stamped at or after each
    period boundary; the embedded stack calls it from on_tick.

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

    def __init__(self, p: dict, task: Task, robot: RobotParams):
        super().__init__()
        self.task = task
        self.start_delay_ns = int(p['start_delay_s'] * 1e9)
        self.f_hover_hz = robot.f_hover_hz
        self.timeout_ns = int(round(p['input_timeout_s'] * 1e9))
        self.wait_for_due_pose = bool(p['wait_for_due_pose'])
        self.overdue_periods = float(p['pose_overdue_periods'])
        self.pose_wait_wall_s = float(p['pose_wait_wall_s'])
        n = int(p['pose_period_samples'])
        from collections import deque
        self._intervals = deque(maxlen=n)
        self._latencies = deque(maxlen=n)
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

    def observe_pose(self, msg) -> list:
        self.inputs_seen += 1
        pp, q = msg.pose.position, msg.pose.orientation
        vals = (pp.x, pp.y, pp.z, q.x, q.y, q.z, q.w)
        if not all(math.isfinite(v) for v in vals):
            return []
        stamp = M.stamp_ns(msg.header)
        if self.pose_ns is not None and stamp > self.pose_ns:
            self._intervals.append(stamp - self.pose_ns)
        if self.now_ns is not None:
            self._latencies.append(max(0, self.now_ns - stamp))
        self.pose_ns = stamp if self.pose_ns is None else max(self.pose_ns, stamp)
        if self.t0_ns is None:
            self.t0_ns = self.pose_ns
            self.task.p0 = np.array(vals[:3])
            if self.task.kind == 'attitude':
                self.task.R0 = quat_to_rot(vals[3:])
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
            out = self.health.report(t_ns, OK, 'ok') if self.health.state[0] else []
        if self.t0_ns is not None:
            t_s = max(0.0, (t_ns - self.t0_ns - self.start_delay_ns) * 1e-9)
            d = min(self.pose_ns, t_ns)
        z3 = (0.0, 0.0, 0.0)
        if self.task.kind == 'attitude':
            sp = self.task.attitude(t_s)
            out.append((C.SETPOINT_ATTITUDE.name,
                        M.setpoint_msg(t_ns, self.task.p0, sp.R_d, z3, sp.Omega_d, z3, sp.Omega_d_dot, d)))
            out.append((C.ACTUATOR_COMMAND.name, M.Command(t_ns, {C.JOINT_FLAP_FREQUENCY: self.f_hover_hz})))
        else:
            sp = self.task.position(t_s)
            out.append((C.SETPOINT_POSITION.name,
                        M.setpoint_msg(t_ns, sp.p_d, np.eye(3), sp.v_d, z3, sp.v_d_dot, z3, d)))
        return out


class _TickUnit(Unit):
    """A unit that computes once per setpoint, when its other inputs are new enough (see module doc).

    The setpoint for tick t waits (pending) until every gate in `_ready` holds; a newer setpoint
    forces the pending one out with whatever is there (the staleness check then decides)."""

    def __init__(self, p: dict):
        super().__init__()
        self.period_ns = int(round(p['control_period_s'] * 1e9))
        self.timeout_ns = int(round(p['input_timeout_s'] * 1e9))
        self.pending = None
        self.last_tick_ns = None

    def on_setpoint(self, msg) -> list:
        out = []
        if self.pending is not None:
            out += self._fire()
        try:
            self.pending = M.parse_setpoint(msg)
        except ValueError as exc:
            self.pending = None
            return out + self._safe(M.stamp_ns(msg.header), f'setpoint dropped: {exc}')
        return out + self._try_fire()

    def _try_fire(self) -> list:
        if self.pending is not None and self._ready(self.pending):
            return self._fire()
        return []

    def _dt_s(self, t: int) -> float:
        dt_ns = self.period_ns if self.last_tick_ns is None else max(0, t - self.last_tick_ns)
        self.last_tick_ns = t
        return dt_ns * 1e-9


# ---------------------------------------------------------------- trajectory
class TrajectoryUnit(_TickUnit):
    """odom + disturbance + position setpoint -> u_t (/flap/control/thrust), the attitude setpoint
    (R_d, Omega_d, Omega_d_dot from the differential tracker at 1 kHz) and flap_frequency (MODEL.md 4.5-4.6).
    Fires once it holds the tick's setpoint and odometry/disturbance at least as new as the pose the
    setpoint names (data_ns)."""

    node_name = 'trajectory_node'

    def __init__(self, p: dict, robot: RobotParams, d_T):
        super().__init__(p)
        name = p['controller']
        self.controller = make_trajectory_controller(name, p[name], robot.mass_kg, robot.g_m_s2)
        da = p['desired_attitude']
        self.desired = DesiredAttitude(d_T, da['eps_k'], da['u_min_m_s2'], da['v_min_m_s'])
        tr = p['tracker']
        self.tracker = DifferentialTracker(tr['K_wf'], tr['k_Rf'], tr['G_f'], tr['dt_s'])
        self.tracker_dt_ns = int(round(tr['dt_s'] * 1e9))
        f_max = p['frequency_max_hz'] or robot.f_max_hz       # 0: the robot's band top (trim study)
        self.thrust = ThrustToFrequency(robot.f_hover_hz, robot.f_min_hz, f_max, robot.g_m_s2)
        self.odom = None
        self.odom_ns = -1
        self.dist = np.zeros(3)
        self.dist_ns = -1
        self.last_good = None      # (R_f, f_hz)
        self.hover_hz = robot.f_hover_hz
        self.tracker_started = False

    def inputs(self):
        return {C.ODOM.name: self.on_odom, C.ESO_DISTURBANCE.name: self.on_disturbance,
                C.SETPOINT_POSITION.name: self.on_setpoint}

    def outputs(self):
        return [C.THRUST_COMMAND.name, C.SETPOINT_ATTITUDE.name, C.ACTUATOR_COMMAND.name, C.CONTROL_STATUS.name]

    def on_odom(self, msg) -> list:
        pp, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
        vals = (pp.x, pp.y, pp.z, v.x, v.y, v.z, q.x, q.y, q.z, q.w)
        if all(math.isfinite(x) for x in vals):
            self.odom = vals
            self.odom_ns = M.stamp_ns(msg.header)
        return self._try_fire()

    def on_disturbance(self, msg) -> list:
        v = msg.vector
        if math.isfinite(v.x) and math.isfinite(v.y) and math.isfinite(v.z):
            self.dist = np.array([v.x, v.y, v.z])
            self.dist_ns = M.stamp_ns(msg.header)
        return self._try_fire()

    def _ready(self, pending) -> bool:
        d = pending[7]
        return self.odom_ns >= d and self.dist_ns >= d

    def _fire(self) -> list:
        t, p_d, _, v_d, _, a_d, _, d = self.pending
        self.pending = None
        if self.odom is None or t - self.odom_ns > self.timeout_ns or t - self.dist_ns > self.timeout_ns:
            return self._safe(t, 'odometry/disturbance missing or older than input_timeout_s: holding')
        out = self.health.report(t, OK, 'ok') if self.health.state[0] else []
        o = self.odom
        p_o, v_o = np.array(o[0:3]), np.array(o[3:6])
        R = quat_to_rot(o[6:10])
        dt_s = self._dt_s(t)
        u = self.controller.u_t(p_o, v_o, self.dist, p_d, v_d, a_d, R, dt_s)
        if not np.all(np.isfinite(u)):
            return out + self._safe(t, 'controller produced a non-finite u_t: holding')
        R_raw = self.desired(u, v_d)
        if not self.tracker_started:
            self.tracker.reset(R_raw)
            self.tracker_started = True
            Rf, wf, wfd = self.tracker.R_f.copy(), np.zeros(3), np.zeros(3)
        else:
            n = max(1, int(round(dt_s * 1e9 / self.tracker_dt_ns)))
            Rf, wf, wfd = self.tracker.step(R_raw, n)
        f = self.thrust(u)
        self.last_good = (Rf, f)
        out.append((C.THRUST_COMMAND.name, M.vector3_stamped(t, C.FRAME_WORLD, u)))
        out.append((C.SETPOINT_ATTITUDE.name, M.setpoint_msg(t, p_d, Rf, v_d, wf, a_d, wfd, d)))
        out.append((C.ACTUATOR_COMMAND.name, M.Command(t, {C.JOINT_FLAP_FREQUENCY: f})))
        return out

    def _safe(self, t: int, why: str) -> list:
        out = self.health.report(t, WARN, why)
        z3 = (0.0, 0.0, 0.0)
        Rf, f = self.last_good if self.last_good is not None else (np.eye(3), self.hover_hz)
        p = self.odom[0:3] if self.odom is not None else z3
        out.append((C.SETPOINT_ATTITUDE.name, M.setpoint_msg(t, p, Rf, z3, z3, z3, z3, min(self.odom_ns, t))))
        out.append((C.ACTUATOR_COMMAND.name, M.Command(t, {C.JOINT_FLAP_FREQUENCY: f})))
        return out


# ---------------------------------------------------------------- attitude
class AttitudeUnit(_TickUnit):
    """pose (attitude) + (filtered) rates + attitude setpoint -> torque (/flap/control/torque) and
    wing_bias_left/right + rudder on /flap/actuators/command (MODEL.md 4.3, 4.7). Fires once it holds
    the tick's setpoint, rates stamped at or after the tick and a pose at least as new as the one the
    setpoint names."""

    node_name = 'attitude_node'

    def __init__(self, p: dict):
        super().__init__(p)
        self.controller = make_attitude_controller(p['controller'], attitude_gains(p))
        self.allocation = Allocation(allocation_gains(p))
        self.use_rate_filter = p['use_rate_filter']
        self.q = None
        self.pose_ns = -1
        self.pose_msg = None
        self.rates = None
        self.rates_ns = -1
        self.rates_msg = None
        self.last_psi = float('nan')

    @property
    def rates_topic(self) -> str:
        return C.IMU_FILTERED.name if self.use_rate_filter else C.IMU.name

    def inputs(self):
        return {C.POSE.name: self.on_pose, self.rates_topic: self.on_rates,
                C.SETPOINT_ATTITUDE.name: self.on_setpoint}

    def outputs(self):
        return [C.TORQUE_COMMAND.name, C.ACTUATOR_COMMAND.name, C.CONTROL_STATUS.name]

    def on_pose(self, msg) -> list:
        # kept as is and read at the tick (a 1 kHz input: parsing each would cost more than the law)
        self.pose_msg = msg
        return self._try_fire() if self.pending is not None else []

    def on_rates(self, msg) -> list:
        self.rates_msg = msg
        return self._try_fire() if self.pending is not None else []

    def _read_inputs(self) -> None:
        """Parse the newest pose/rates messages; a non-finite one leaves the last good value."""
        if self.pose_msg is not None:
            msg, self.pose_msg = self.pose_msg, None
            q = msg.pose.orientation
            v = (q.x, q.y, q.z, q.w)
            if math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2]) and math.isfinite(v[3]):
                self.q = v
                self.pose_ns = M.stamp_ns(msg.header)
        if self.rates_msg is not None:
            msg, self.rates_msg = self.rates_msg, None
            w = msg.angular_velocity
            v = (w.x, w.y, w.z)
            if math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2]):
                self.rates = v
                self.rates_ns = M.stamp_ns(msg.header)

    def _ready(self, pending) -> bool:
        self._read_inputs()
        return self.rates_ns >= pending[0] and self.pose_ns >= pending[7]

    def _fire(self) -> list:
        self._read_inputs()
        t, _, R_d, _, w_d, _, wd_d, _ = self.pending
        self.pending = None
        if self.q is None or self.rates is None or t - self.pose_ns > self.timeout_ns or t - self.rates_ns > self.timeout_ns:
            return self._safe(t, 'pose/rates missing or older than input_timeout_s: neutral actuators')
        out = self.health.report(t, OK, 'ok') if self.health.state[0] else []
        R = quat_to_rot(self.q)
        tau = self.controller.torque(R, np.array(self.rates), R_d, w_d, wd_d, self._dt_s(t))
        if not np.all(np.isfinite(tau)):
            self.controller.reset()
            return out + self._safe(t, 'controller produced a non-finite torque: neutral actuators (controller reset)')
        self.last_psi = self.controller.last_errors.psi
        out.append((C.TORQUE_COMMAND.name, M.vector3_stamped(t, C.FRAME_BODY, tau)))
        out.append((C.ACTUATOR_COMMAND.name, M.Command(t, self.allocation(tau))))
        return out

    def _safe(self, t: int, why: str) -> list:
        out = self.health.report(t, WARN, why)
        out.append((C.TORQUE_COMMAND.name, M.vector3_stamped(t, C.FRAME_BODY, (0.0, 0.0, 0.0))))
        out.append((C.ACTUATOR_COMMAND.name, M.Command(
            t, {C.JOINT_WING_BIAS_LEFT: 0.0, C.JOINT_WING_BIAS_RIGHT: 0.0, C.JOINT_RUDDER: 0.0})))
        return out


def check_no_sim_only(unit: Unit) -> None:
    """Raise if a unit subscribes to a sim-only topic (contract.SIM_ONLY_TOPICS)."""
    bad = sorted(set(unit.inputs()) & set(C.SIM_ONLY_TOPICS))
    if bad:
        raise RuntimeError(f'{unit.node_name} subscribes to sim-only topics {bad}')
