"""Drives: crank kinematics and slew-limited servos (MODEL.md section 1). Plain Python, no MuJoCo.

Crank: the phase integrates the flapping frequency, theta' = 2 pi f, and the frequency follows the
commanded one at most `frequency_slew_hz_s` per second (clamped to the crank's frequency range);
the stroke is phi = A sin(theta) + mean, phi' = A cos(theta) 2 pi f. Each driven joint tracks
sign * phi + offset (the second link of the X-wing is mirrored: sign -1).

Servo: the output moves towards the commanded value (clamped to its range) at most `slew_rad_s`.
"""
from __future__ import annotations

import math


class SlewLimiter:
    """Value that follows a target at a bounded rate. rate <= 0 means no limit (jumps to the target).

    value: current output; rate: the rate applied in the last step (units/s).
    """

    __slots__ = ('value', 'max_rate', 'low', 'high', 'rate')

    def __init__(self, initial: float, max_rate: float, low: float = -math.inf, high: float = math.inf):
        self.low, self.high = float(low), float(high)
        self.value = min(max(float(initial), self.low), self.high)
        self.max_rate = float(max_rate)
        self.rate = 0.0

    def step(self, target: float, dt_s: float) -> float:
        """Move towards target (clamped to [low, high]) over dt_s; returns the new value."""
        t = min(max(target, self.low), self.high)
        delta = t - self.value
        if self.max_rate > 0.0:
            lim = self.max_rate * dt_s
            if delta > lim:
                delta = lim
            elif delta < -lim:
                delta = -lim
        self.value += delta
        self.rate = delta / dt_s
        return self.value


class CrankKinematics:
    """Stroke of one crank. amplitude_rad, mean_rad: phi = A sin(theta) + mean; frequency_range_hz
    clamps the commanded frequency; frequency_slew_hz_s bounds its rate (0: no limit).

    State: theta_rad (phase), freq_hz (current frequency), phi_rad, phi_dot_rad_s, phi_ddot_rad_s2.
    """

    __slots__ = ('amplitude', 'mean', 'freq', 'theta_rad', 'phi_rad', 'phi_dot_rad_s', 'phi_ddot_rad_s2')

    def __init__(self, amplitude_rad: float, mean_rad: float, frequency_range_hz, frequency_slew_hz_s: float,
                 initial_freq_hz: float = 0.0, initial_phase_rad: float = 0.0):
        self.amplitude = float(amplitude_rad)
        self.mean = float(mean_rad)
        self.freq = SlewLimiter(initial_freq_hz, frequency_slew_hz_s, *frequency_range_hz)
        self.theta_rad = float(initial_phase_rad)
        self._update()

    @property
    def freq_hz(self) -> float:
        return self.freq.value

    def _update(self) -> None:
        s, c = math.sin(self.theta_rad), math.cos(self.theta_rad)
        self.phi_rad = self.amplitude * s + self.mean
        w = 2.0 * math.pi * self.freq.value
        self.phi_dot_rad_s = self.amplitude * c * w
        # phi'' = -A w^2 sin(theta) + A cos(theta) 2 pi f' (f' = the slew applied in the last step)
        self.phi_ddot_rad_s2 = -self.amplitude * s * w * w + self.amplitude * c * 2.0 * math.pi * self.freq.rate

    def step(self, freq_cmd_hz: float, dt_s: float) -> None:
        """Advance by dt_s: frequency towards freq_cmd_hz (slew-limited), then the phase."""
        self.freq.step(freq_cmd_hz, dt_s)
        self.theta_rad = (self.theta_rad + 2.0 * math.pi * self.freq.value * dt_s) % (2.0 * math.pi)
        self._update()
