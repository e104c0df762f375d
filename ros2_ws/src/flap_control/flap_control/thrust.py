"""Thrust to flapping frequency, docs/model.md section 4.6 (last item).

    f = f_hover / g * |u_t|,  clamped to the robot's band [f_min, f_max]

u_t (m/s^2, world) is the virtual input; f (Hz). f_hover and the band are properties of the robot
found by the simulator's trim study (about 19 Hz here, not the paper's 11 Hz), read from the robot's
config, never from control.yaml.
"""
from __future__ import annotations

import math


class ThrustToFrequency:
    """f_hover_hz, band (f_min_hz, f_max_hz), g_m_s2."""

    def __init__(self, f_hover_hz: float, f_min_hz: float, f_max_hz: float, g_m_s2: float):
        if not 0.0 < f_min_hz <= f_hover_hz <= f_max_hz:
            raise ValueError(f'need 0 < f_min <= f_hover <= f_max, got {f_min_hz}, {f_hover_hz}, {f_max_hz} Hz')
        self.f_hover_hz, self.f_min_hz, self.f_max_hz, self.g = (float(f_hover_hz), float(f_min_hz),
                                                                 float(f_max_hz), float(g_m_s2))

    def __call__(self, u_t) -> float:
        """Frequency (Hz) for the virtual input u_t (3,) m/s^2 (a |u_t| too large for a float: f_max)."""
        try:
            n = math.sqrt(float(u_t[0]) ** 2 + float(u_t[1]) ** 2 + float(u_t[2]) ** 2)
        except OverflowError:
            n = math.inf
        f = self.f_hover_hz / self.g * n
        return min(self.f_max_hz, max(self.f_min_hz, f))
