"""Actuation allocation of MODEL.md section 4.7: torque command -> wing biases and rudder.

    pitch_cmd = clip(k_pitch tau_y, +-pitch_limit)      (authors: k_pitch = -1, limit 0.7)
    yaw_cmd   = clip(k_yaw tau_z, +-yaw_limit)          (authors: k_yaw = 0.3, limit 0.3)
    roll_cmd  = clip(clip(k_roll tau_x, +-roll_limit), +-rudder_limit)   (authors: -0.5, 0.8, then pi/4)
    wing_bias_left  = clip(pitch_cmd - yaw_cmd, +-bias_limit)   (rad, positive = dorsal)
    wing_bias_right = clip(pitch_cmd + yaw_cmd, +-bias_limit)
    rudder          = rudder_sign * roll_cmd                    (rad about the rudder hinge)

tau (N m) is body-frame (FLU). The gains k_* carry the signs; they and every limit come from
config/control.yaml (allocation section). rudder_sign maps MODEL.md's "r > 0 turns the rudder to the
right" onto the simulator's rudder joint direction.
"""
from __future__ import annotations

from dataclasses import dataclass

from flap_msgs_py.contract import JOINT_RUDDER, JOINT_WING_BIAS_LEFT, JOINT_WING_BIAS_RIGHT


def _clip(x: float, lim: float) -> float:
    return lim if x > lim else (-lim if x < -lim else x)


@dataclass(frozen=True)
class AllocationGains:
    k_pitch: float = -1.0
    pitch_limit: float = 0.7
    k_yaw: float = 0.3
    yaw_limit: float = 0.3
    k_roll: float = -0.5
    roll_limit: float = 0.8
    rudder_limit: float = 0.7853981633974483
    bias_limit: float = 0.7853981633974483
    rudder_sign: float = 1.0


class Allocation:
    """Torque -> (pitch, yaw, roll) commands -> actuator angles (rad)."""

    def __init__(self, gains: AllocationGains):
        self.gains = gains

    def commands(self, tau) -> tuple[float, float, float]:
        """(pitch_cmd, yaw_cmd, roll_cmd) in rad for the torque tau (3,) N m."""
        g = self.gains
        pitch = _clip(g.k_pitch * float(tau[1]), g.pitch_limit)
        yaw = _clip(g.k_yaw * float(tau[2]), g.yaw_limit)
        roll = _clip(_clip(g.k_roll * float(tau[0]), g.roll_limit), g.rudder_limit)
        return pitch, yaw, roll

    @staticmethod
    def biases(pitch_cmd: float, yaw_cmd: float, bias_limit: float) -> tuple[float, float]:
        """MODEL.md 4.7 table: left = pitch - yaw, right = pitch + yaw, each within +-bias_limit."""
        return _clip(pitch_cmd - yaw_cmd, bias_limit), _clip(pitch_cmd + yaw_cmd, bias_limit)

    def __call__(self, tau) -> dict:
        """{'wing_bias_left', 'wing_bias_right', 'rudder'} in rad for the torque tau (N m, body)."""
        pitch, yaw, roll = self.commands(tau)
        left, right = self.biases(pitch, yaw, self.gains.bias_limit)
        return {JOINT_WING_BIAS_LEFT: left, JOINT_WING_BIAS_RIGHT: right, JOINT_RUDDER: self.gains.rudder_sign * roll}
