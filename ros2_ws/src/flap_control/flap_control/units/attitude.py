"""AttitudeUnit: pose + (filtered) rates + attitude setpoint -> torque and the actuators (docs/model.md 4.3, 4.7)."""
from __future__ import annotations

import math

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import quat_to_rot

from ..allocation import load_allocation
from ..attitude import make_attitude_controller
from ..params import AttitudeParams
from ..plugin import Controller, load_controller
from ..records import ActuatorCommand, ImuSample, PoseSample, Setpoint, StampedVector
from .base import WARN, TickUnit


class BuiltinLaw:
    """A law of flap_control.attitude (tau1/tau2/tau3) as a plugin.Controller."""

    def __init__(self, law):
        self.law = law
        self.R = None
        self.Omega = None

    def on_imu(self, sample: ImuSample) -> None:
        self.Omega = np.array(sample.angular_velocity)

    def on_pose(self, sample: PoseSample) -> None:
        self.R = quat_to_rot(sample.orientation)

    def on_tick(self, t_s: float, dt_s: float, sp: Setpoint):
        return self.law.torque(self.R, self.Omega, sp.R_d, sp.Omega_d, sp.Omega_d_dot, dt_s)

    def reset(self) -> None:
        self.law.reset()

    @property
    def last_psi(self) -> float:
        err = self.law.last_errors
        return err.psi if err is not None else math.nan


def make_controller(p: AttitudeParams) -> Controller:
    """The plugin p.plugin names, else the built-in law p.controller."""
    if p.plugin:
        return load_controller(p.plugin, p.plugin_params)
    return BuiltinLaw(make_attitude_controller(p.controller, p.gains))


class AttitudeUnit(TickUnit):
    """pose (attitude) + (filtered) rates + attitude setpoint -> torque (/flap/control/torque) and
    the robot's allocation outputs (X-wing: wing_bias_left/right + rudder) on /flap/actuators/command. Fires once it holds the tick's
    setpoint, rates stamped at or after the tick and a pose at least as new as the one the setpoint
    names. The torque comes from a plugin.Controller (the built-in law or a user's); stale or
    missing inputs, or a non-finite torque: zero torque and neutral actuators."""

    node_name = 'attitude_node'
    setpoint_topic = C.SETPOINT_ATTITUDE.name

    def __init__(self, p: AttitudeParams, controller: Controller | None = None, robot=None):
        super().__init__(p.control_period_s, p.input_timeout_s)
        self.controller = controller if controller is not None else make_controller(p)
        # robot: RobotParams or a robot config name/path (None: the default robot)
        self.allocation = load_allocation(robot, p.allocation)
        self.use_rate_filter = p.use_rate_filter
        self.pose_ns = -1
        self.rates_ns = -1

    @property
    def rates_topic(self) -> str:
        return C.IMU_FILTERED.name if self.use_rate_filter else C.IMU.name

    @property
    def last_psi(self) -> float:
        """The attitude error Psi of the last tick (built-in laws; NaN otherwise)."""
        return getattr(self.controller, 'last_psi', math.nan)

    def inputs(self):
        return {C.POSE.name: self.on_pose, self.rates_topic: self.on_rates,
                C.SETPOINT_ATTITUDE.name: self.on_setpoint}

    def outputs(self):
        return [C.TORQUE_COMMAND.name, C.ACTUATOR_COMMAND.name, C.CONTROL_STATUS.name]

    def on_pose(self, s: PoseSample) -> list:
        self.pose_ns = s.t_ns
        self.controller.on_pose(s)
        return self._try_fire() if self.pending is not None else []

    def on_rates(self, s: ImuSample) -> list:
        self.rates_ns = s.t_ns
        self.controller.on_imu(s)
        return self._try_fire() if self.pending is not None else []

    def _ready(self, sp: Setpoint) -> bool:
        return self.rates_ns >= sp.t_ns and self.pose_ns >= sp.data_ns

    def _fire(self) -> list:
        sp, self.pending = self.pending, None
        t = sp.t_ns
        if self.pose_ns < 0 or self.rates_ns < 0 or t - self.pose_ns > self.timeout_ns or t - self.rates_ns > self.timeout_ns:
            return self._safe(t, 'pose/rates missing or older than input_timeout_s: neutral actuators')
        out = self.health.ok(t)
        tau = np.asarray(self.controller.on_tick(t * 1e-9, self._dt_s(t), sp), dtype=float)
        if tau.shape != (3,) or not np.all(np.isfinite(tau)):
            self.controller.reset()
            return out + self._safe(t, 'controller produced a non-finite torque: neutral actuators (controller reset)')
        out.append((C.TORQUE_COMMAND.name, StampedVector(t, C.FRAME_BODY, (float(tau[0]), float(tau[1]), float(tau[2])))))
        out.append((C.ACTUATOR_COMMAND.name, ActuatorCommand(t, self.allocation(tau))))
        return out

    def _safe(self, t: int, why: str) -> list:
        out = self.health.report(t, WARN, why)
        out.append((C.TORQUE_COMMAND.name, StampedVector(t, C.FRAME_BODY, (0.0, 0.0, 0.0))))
        out.append((C.ACTUATOR_COMMAND.name, ActuatorCommand(t, self.allocation.neutral())))
        return out
