"""Channel map: actuator joint values <-> RC pulse widths (us), both ways.

For each joint (config/bridge.yaml `channels.joints`):

    us = clamp(neutral_us + s * us_per_unit * clamp(value, value_min, value_max), min_us, max_us)
    value = (us - neutral_us) / (s * us_per_unit)             (the inverse, used by from_us)

with s = -1 for an inverted channel, +1 otherwise. Joint values are in the contract's units
(rad for wing biases and rudder, Hz for flap_frequency). The flapping motor channel maps frequency
linearly to throttle: 0 Hz = stop (neutral_us, 2100 us), full throttle (900 us) at
1200 us / us_per_unit; commanded frequencies are first limited to the robot's controller band
(`band_from_robot`: the robot config's flight.frequency_band, else value_min..value_max): a
frequency below the band (negative included) sends the motor stop (failsafe_us), one above it is
refused (`reject_reason`; BridgeCore then goes to failsafe): the motor never gets a throttle outside
the band. Not armed -> failsafe_us (motor stop, servos neutral). Channels no joint uses carry
unused_us. Servo joints are limited to value_min..value_max.

    cmap = ChannelMap.from_config()
    us = cmap.to_us({'rudder': 0.1, 'flap_frequency': 18.0})   # list of `count` pulse widths
    cmap.from_us(us)                                           # {'rudder': ~0.1, 'flap_frequency': ~18.0, ...}
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Mapping, Sequence

from flap_msgs_py.config import ConfigError
from flap_msgs_py.contract import JOINT_FLAP_FREQUENCY

from .config import load_bridge_config


@dataclass(frozen=True)
class ChannelSpec:
    """One joint's channel: index (0-based), neutral_us at value 0, us_per_unit, inversion, limits."""

    joint: str
    channel: int
    neutral_us: float
    us_per_unit: float
    inverted: bool
    min_us: float
    max_us: float
    value_min: float
    value_max: float
    failsafe_us: float

    @property
    def motor(self) -> bool:
        """The flapping motor (flap_frequency): out-of-band values stop it or are refused, never limited."""
        return self.joint == JOINT_FLAP_FREQUENCY

    @property
    def sign(self) -> float:
        return -1.0 if self.inverted else 1.0

    def value_to_us(self, value: float) -> float:
        """Joint value -> pulse width (us), value and pulse both limited; the motor outside its band: stop."""
        if self.motor and not self.value_min <= float(value) <= self.value_max:
            return self.failsafe_us
        v = min(max(float(value), self.value_min), self.value_max)
        us = self.neutral_us + self.sign * self.us_per_unit * v
        return min(max(us, self.min_us), self.max_us)

    def us_to_value(self, us: float) -> float:
        """Pulse width (us) -> joint value (no limiting: a log shows what was sent)."""
        return (float(us) - self.neutral_us) / (self.sign * self.us_per_unit)


class ChannelMap:
    """Joint name -> ChannelSpec for `count` RC channels."""

    def __init__(self, specs: Sequence[ChannelSpec], count: int = 16, unused_us: float = 1500.0):
        self.specs = {s.joint: s for s in specs}
        self.count = int(count)
        self.unused_us = float(unused_us)
        used = {}
        for s in specs:
            if s.channel >= self.count:
                raise ConfigError(f'channel map: joint {s.joint!r} uses channel {s.channel} but only '
                                  f'{self.count} channels exist. Fix: lower channel or raise channels.count')
            if s.channel in used:
                raise ConfigError(f'channel map: joints {used[s.channel]!r} and {s.joint!r} both use channel '
                                  f'{s.channel}. Fix: give each joint its own channel')
            if s.min_us >= s.max_us:
                raise ConfigError(f'channel map: joint {s.joint!r}: min_us {s.min_us} >= max_us {s.max_us}. '
                                  'Fix: min_us must be below max_us')
            if s.value_min > s.value_max:
                raise ConfigError(f'channel map: joint {s.joint!r}: value_min > value_max. Fix: swap them')
            if not s.min_us <= s.failsafe_us <= s.max_us:
                raise ConfigError(f'channel map: joint {s.joint!r}: failsafe_us {s.failsafe_us} outside '
                                  f'[{s.min_us}, {s.max_us}]. Fix: put it within the limits')
            used[s.channel] = s.joint

    @classmethod
    def from_dict(cls, channels: Mapping) -> 'ChannelMap':
        """From the validated `channels` section of bridge.yaml. With band_from_robot set, the
        flap_frequency limits are the robot's controller band (robot config flight.frequency_band)."""
        band = None
        if channels.get('band_from_robot'):
            from flap_control.robot_params import load_robot_params
            rp = load_robot_params(channels['band_from_robot'])
            band = (rp.f_min_hz, rp.f_max_hz)
        specs = []
        for joint, c in channels['joints'].items():
            c = dict(c)
            if band is not None and joint == JOINT_FLAP_FREQUENCY:
                c['value_min'], c['value_max'] = band
            fs = c.get('failsafe_us')
            specs.append(ChannelSpec(joint=joint, channel=c['channel'], neutral_us=c['neutral_us'],
                                     us_per_unit=c['us_per_unit'], inverted=c['inverted'], min_us=c['min_us'],
                                     max_us=c['max_us'], value_min=c['value_min'], value_max=c['value_max'],
                                     failsafe_us=c['neutral_us'] if fs is None else fs))
        return cls(specs, channels['count'], channels['unused_us'])

    @classmethod
    def from_config(cls, path: str | os.PathLike | None = None) -> 'ChannelMap':
        """From config/bridge.yaml (or path)."""
        return cls.from_dict(load_bridge_config(path)['channels'])

    @property
    def joints(self) -> tuple[str, ...]:
        return tuple(self.specs)

    def reject_reason(self, joint: str, value: float, abs_max: float) -> str | None:
        """Why a commanded value must not be used (None: usable): unknown joint, non-finite or
        |value| > abs_max, a motor frequency above its band."""
        s = self.specs.get(joint)
        if s is None:
            return f'unknown joint name {joint!r}; expected one of {sorted(self.specs)}'
        v = float(value)
        if not math.isfinite(v) or abs(v) > abs_max:
            return f'value {value!r} for {joint!r} not finite or |value| > {abs_max:g}; ignored'
        if self.above_motor_band(joint, v):
            return f'{joint} {v:g} above the band [{s.value_min:g}, {s.value_max:g}]; refused (failsafe)'
        return None

    def above_motor_band(self, joint: str, value: float) -> bool:
        """True for a finite motor frequency above its band (a controller fault, not a glitch)."""
        s = self.specs.get(joint)
        return s is not None and s.motor and math.isfinite(float(value)) and float(value) > s.value_max

    def failsafe_us(self) -> list[float]:
        """Pulse widths sent when not armed: motor stop, servos neutral, unused channels unused_us."""
        out = [self.unused_us] * self.count
        for s in self.specs.values():
            out[s.channel] = s.failsafe_us
        return out

    def neutral_values(self) -> dict[str, float]:
        """Joint values that the failsafe pulses stand for."""
        return {j: s.us_to_value(s.failsafe_us) for j, s in self.specs.items()}

    def to_us(self, values: Mapping[str, float], fallback: Mapping[str, float] | None = None) -> list[float]:
        """Joint values -> `count` pulse widths. A joint missing from values (or non-finite) takes its
        fallback value if given, else its failsafe pulse."""
        out = self.failsafe_us()
        for joint, s in self.specs.items():
            v = values.get(joint)
            if v is None or not math.isfinite(float(v)):
                v = None if fallback is None else fallback.get(joint)
            if v is not None and math.isfinite(float(v)):
                out[s.channel] = s.value_to_us(v)
        return out

    def from_us(self, us: Sequence[float]) -> dict[str, float]:
        """Pulse widths (indexed by channel) -> joint values; joints whose channel is missing are skipped."""
        out = {}
        for joint, s in self.specs.items():
            if s.channel < len(us):
                out[joint] = s.us_to_value(us[s.channel])
        return out
