"""The X-wing's bias mixing: pitch and yaw commands -> left and right wing biases (rad).

One table shared by the controllers' allocation (flap_control.allocation) and the aerodynamic studies
that set the biases directly (flap_sim.studies):

    wing_bias_left  = clip(pitch - yaw, +-limit)
    wing_bias_right = clip(pitch + yaw, +-limit)

Positive bias is dorsal; all angles in rad. See docs/model.md (allocation).
"""
from __future__ import annotations


def clip(x: float, lim: float) -> float:
    """x limited to [-lim, lim]."""
    return lim if x > lim else (-lim if x < -lim else x)


def wing_biases(pitch_cmd: float, yaw_cmd: float, bias_limit: float) -> tuple[float, float]:
    """(left, right) wing bias in rad: left = pitch - yaw, right = pitch + yaw, each within +-bias_limit."""
    return clip(pitch_cmd - yaw_cmd, bias_limit), clip(pitch_cmd + yaw_cmd, bias_limit)
