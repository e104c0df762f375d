"""TrajectoryUnit: odom + disturbance + position setpoint -> thrust, attitude setpoint, flap frequency
(docs/model.md 4.5-4.6)."""
from __future__ import annotations

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import quat_to_rot

from ..desired_attitude import DesiredAttitude
from ..params import TrajectoryParams
from ..records import ActuatorCommand, OdometrySample, Setpoint, StampedVector
from ..robot_params import RobotParams
from ..thrust import ThrustToFrequency
from ..tracker import DifferentialTracker
from ..trajectory import make_trajectory_controller
from .base import WARN, TickUnit

_Z3 = (0.0, 0.0, 0.0)


class TrajectoryUnit(TickUnit):
    """odom + disturbance + position setpoint -> u_t (/flap/control/thrust), the attitude setpoint
    (R_d, Omega_d, Omega_d_dot from the differential tracker at 1 kHz) and flap_frequency.
    Fires once it holds the tick's setpoint and odometry/disturbance at least as new as the pose the
    setpoint names (data_ns). Stale or missing inputs: the last good attitude setpoint and frequency
    (else upright at hover frequency)."""

    node_name = 'trajectory_node'
    setpoint_topic = C.SETPOINT_POSITION.name

    def __init__(self, p: TrajectoryParams, robot: RobotParams, d_T):
        super().__init__(p.control_period_s, p.input_timeout_s)
        self.controller = make_trajectory_controller(p.controller, p.gains, robot.mass_kg, robot.g_m_s2)
        da = p.desired_attitude
        self.desired = DesiredAttitude(d_T, da.eps_k, da.u_min_m_s2, da.v_min_m_s)
        tr = p.tracker
        self.tracker = DifferentialTracker(tr.K_wf, tr.k_Rf, tr.G_f, tr.dt_s)
        self.tracker_dt_ns = int(round(tr.dt_s * 1e9))
        f_max = p.frequency_max_hz or robot.f_max_hz       # 0: the robot's band top (trim study)
        self.thrust = ThrustToFrequency(robot.f_hover_hz, robot.f_min_hz, f_max, robot.g_m_s2)
        self.odom: OdometrySample | None = None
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

    def on_odom(self, o: OdometrySample) -> list:
        self.odom = o
        self.odom_ns = o.t_ns
        return self._try_fire()

    def on_disturbance(self, z: StampedVector) -> list:
        self.dist = np.array(z.vector)
        self.dist_ns = z.t_ns
        return self._try_fire()

    def _ready(self, sp: Setpoint) -> bool:
        return self.odom_ns >= sp.data_ns and self.dist_ns >= sp.data_ns

    def _fire(self) -> list:
        sp, self.pending = self.pending, None
        t = sp.t_ns
        if self.odom is None or t - self.odom_ns > self.timeout_ns or t - self.dist_ns > self.timeout_ns:
            return self._safe(t, 'odometry/disturbance missing or older than input_timeout_s: holding')
        out = self.health.ok(t)
        o = self.odom
        p_o, v_o = np.array(o.position), np.array(o.velocity)
        R = quat_to_rot(o.orientation)
        dt_s = self._dt_s(t)
        p_d, v_d, a_d = sp.p_d, sp.v_d, sp.a_d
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
        if not (np.all(np.isfinite(Rf)) and np.all(np.isfinite(wf)) and np.all(np.isfinite(wfd))):
            self.tracker_started = False           # restarts at the next tick's R_raw
            return out + self._safe(t, 'tracker state non-finite: tracker reset, holding')
        f = self.thrust(u)
        self.last_good = (Rf, f)
        out.append((C.THRUST_COMMAND.name, StampedVector(t, C.FRAME_WORLD, (float(u[0]), float(u[1]), float(u[2])))))
        out.append((C.SETPOINT_ATTITUDE.name, Setpoint.build(t, p_d, Rf, v_d, wf, a_d, wfd, sp.data_ns)))
        out.append((C.ACTUATOR_COMMAND.name, ActuatorCommand(t, {C.JOINT_FLAP_FREQUENCY: f})))
        return out

    def _safe(self, t: int, why: str) -> list:
        out = self.health.report(t, WARN, why)
        Rf, f = self.last_good if self.last_good is not None else (np.eye(3), self.hover_hz)
        p = self.odom.position if self.odom is not None else _Z3
        out.append((C.SETPOINT_ATTITUDE.name, Setpoint.build(t, p, Rf, _Z3, _Z3, _Z3, _Z3, min(self.odom_ns, t))))
        out.append((C.ACTUATOR_COMMAND.name, ActuatorCommand(t, {C.JOINT_FLAP_FREQUENCY: f})))
        return out
