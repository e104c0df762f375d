"""A PD attitude controller on SO(3) as a user plug-in (flap_control.plugin.Controller).

    tau = -k_R e_R - k_Omega e_Omega,   e_R = vee(R_d^T R - R^T R_d) / 2,   e_Omega = Omega - R^T R_d Omega_d

with R the measured attitude (body -> world, from /flap/pose), Omega the body FLU rates (rad/s, from
the filtered IMU), and the torque clipped to torque_limit_n_m per axis. Gains: config/plugins/pd_attitude.yaml.
"""
from __future__ import annotations

import numpy as np

from flap_msgs_py.conversions import quat_to_rot
from flap_msgs_py.so3 import e_Omega, e_R

from ..records import ImuSample, PoseSample, Setpoint


class PdAttitude:
    """PD attitude law; k_R in N m (per unit e_R), k_Omega in N m s/rad, torque_limit_n_m in N m."""

    def __init__(self, k_R: float, k_Omega: float, torque_limit_n_m: float):
        self.k_R, self.k_Omega, self.limit = float(k_R), float(k_Omega), float(torque_limit_n_m)
        self.R = np.eye(3)
        self.Omega = np.zeros(3)

    def on_imu(self, sample: ImuSample) -> None:
        self.Omega = np.array(sample.angular_velocity)

    def on_pose(self, sample: PoseSample) -> None:
        self.R = quat_to_rot(sample.orientation)

    def on_tick(self, t_s: float, dt_s: float, setpoint: Setpoint) -> np.ndarray:
        err_R = e_R(self.R, setpoint.R_d)
        err_W = e_Omega(self.R, setpoint.R_d, self.Omega, setpoint.Omega_d)
        tau = -self.k_R * err_R - self.k_Omega * err_W
        return np.clip(tau, -self.limit, self.limit)

    def reset(self) -> None:
        self.Omega = np.zeros(3)
