"""Actuation allocation of docs/model.md section 4.7: torque command -> wing biases and rudder.

    pitch_cmd = clip(k_pitch tau_y, +-pitch_limit)      (authors: k_pitch = -1, limit 0.7)
    yaw_cmd   = clip(k_yaw tau[differential_axis], +-yaw_limit)          (authors: axis Z, k_yaw = 0.3, limit 0.3)
    roll_cmd  = clip(clip(k_roll tau[rudder_axis], +-roll_limit), +-rudder_limit)   (authors: axis X, -0.5, 0.8, then pi/4)
    wing_bias_left  = clip(pitch_cmd + pitch_trim - yaw_cmd, +-bias_limit)   (rad, positive = dorsal)
    wing_bias_right = clip(pitch_cmd + pitch_trim + yaw_cmd, +-bias_limit)
    rudder          = clip(rudder_sign * roll_cmd + rudder_trim, +-rudder_limit)   (rad about the rudder hinge)

pitch_trim (rad, added to the pitch command before the bias limits) and rudder_trim (rad) are the
actuator trims at zero torque, like an RC transmitter's trims (0 = the paper's allocation).

tau (N m) is body-frame (FLU). The gains k_* carry the signs; they and every limit come from
config/control.yaml (allocation section). rudder_sign maps docs/model.md's "r > 0 turns the rudder to the
right" onto the simulator's rudder joint direction.

differential_axis / rudder_axis (0 = body X, 1 = Y, 2 = Z) name the body axis whose torque the
left/right bias difference and the rudder answer; the paper's allocation is 2 (yaw) and 0 (roll).
They exist because a robot's free-flight response decides which actuator moves which axis (the
simulated X-wing's differential bias rolls it about X and its rudder yaws it about Z; see
config/control.yaml and README flap_control).
"""
from __future__ import annotations

from dataclasses import dataclass

from flap_msgs_py.contract import JOINT_RUDDER, JOINT_WING_BIAS_LEFT, JOINT_WING_BIAS_RIGHT
from flap_msgs_py.mixing import clip as _clip
from flap_msgs_py.mixing import wing_biases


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
    differential_axis: int = 2
    rudder_axis: int = 0
    pitch_trim: float = 0.0
    rudder_trim: float = 0.0

    def __post_init__(self):
        axes = (int(self.differential_axis), int(self.rudder_axis))
        if any(a not in (0, 1, 2) for a in axes) or axes[0] == axes[1] or 1 in axes:
            raise ValueError(f'allocation: differential_axis and rudder_axis must be two different axes out '
                             f'of 0 (X) and 2 (Z) (Y is the common bias, pitch); got {axes}: fix '
                             f'config/control.yaml attitude_node.allocation')


class Allocation:
    """Torque -> (pitch, yaw, roll) commands -> actuator angles (rad)."""

    def __init__(self, gains: AllocationGains):
        self.gains = gains

    def commands(self, tau) -> tuple[float, float, float]:
        """(pitch_cmd, yaw_cmd, roll_cmd) in rad for the torque tau (3,) N m."""
        g = self.gains
        pitch = _clip(g.k_pitch * float(tau[1]), g.pitch_limit)
        yaw = _clip(g.k_yaw * float(tau[int(g.differential_axis)]), g.yaw_limit)
        roll = _clip(_clip(g.k_roll * float(tau[int(g.rudder_axis)]), g.roll_limit), g.rudder_limit)
        return pitch, yaw, roll

    @staticmethod
    def biases(pitch_cmd: float, yaw_cmd: float, bias_limit: float) -> tuple[float, float]:
        """The bias table (flap_msgs_py.mixing.wing_biases): left = pitch - yaw, right = pitch + yaw."""
        return wing_biases(pitch_cmd, yaw_cmd, bias_limit)

    def __call__(self, tau) -> dict:
        """{'wing_bias_left', 'wing_bias_right', 'rudder'} in rad for the torque tau (N m, body)."""
        g = self.gains
        pitch, yaw, roll = self.commands(tau)
        left, right = self.biases(pitch + g.pitch_trim, yaw, g.bias_limit)
        rudder = _clip(g.rudder_sign * roll + g.rudder_trim, g.rudder_limit)
        return {JOINT_WING_BIAS_LEFT: left, JOINT_WING_BIAS_RIGHT: right, JOINT_RUDDER: rudder}
