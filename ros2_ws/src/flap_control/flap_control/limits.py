"""What the control units accept as input (config/control.yaml `input_limits`), and the finiteness of
what they publish.

A value that is non-finite, or finite but beyond its quantity's bound (a position of 1e300 m, a
quaternion of norm 1e308), is not a measurement: flap_control.messages.from_msg rejects the whole
message with the reason (InputLimits.check), and the unit drops it like any input the edge cannot
turn into a record (Unit.on_bad_input: the last good value stays, the drop is counted and reported).
The units therefore only ever see finite records of bounded magnitude. The bounds are per quantity,
shared by every node:

    limits = load_input_limits()                   # config/control.yaml input_limits
    limits.check(C.POSE.name, pose)                # None, or why the sample is no measurement

first_non_finite(record) is the last guard on everything a node or the embedded stack publishes.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.config import Field, config_path, load_config

from .records import ActuatorCommand, HealthStatus, ImuSample, OdometrySample, PoseSample, Setpoint, StampedVector

LIMITS_SCHEMA = {
    'position_m': Field(float, unit='m', range=(0.0, None), doc='each component of a position'),
    'velocity_m_s': Field(float, unit='m/s', range=(0.0, None), doc='each component of a velocity'),
    'acceleration_m_s2': Field(float, unit='m/s^2', range=(0.0, None),
                               doc='IMU specific force, thrust u_t, setpoint acceleration'),
    'angular_velocity_rad_s': Field(float, unit='rad/s', range=(0.0, None), doc='IMU rates, setpoint Omega_d'),
    'angular_acceleration_rad_s2': Field(float, range=(0.0, None), doc='rad/s^2, setpoint Omega_d_dot'),
    'force_n': Field(float, unit='N', range=(0.0, None), doc='ESO disturbance'),
    'quaternion_norm_tolerance': Field(float, range=(0.0, 1.0), doc='| |q| - 1 | of an orientation'),
}
# quantity -> (unit, key of input_limits)
_QUANTITIES = {
    'position': ('m', 'position_m'), 'velocity': ('m/s', 'velocity_m_s'),
    'acceleration': ('m/s^2', 'acceleration_m_s2'), 'angular_velocity': ('rad/s', 'angular_velocity_rad_s'),
    'angular_acceleration': ('rad/s^2', 'angular_acceleration_rad_s2'), 'force': ('N', 'force_n'),
}
_AXES = 'xyzw'
_FLOAT_MAX = sys.float_info.max          # "finite" as a bound
# record type -> ((field, label, quantity), ...); quantity 'quaternion', 'orientation' (a quaternion
# that may be all zeros: an IMU that gives none, sensor_msgs/Imu's convention) or None (finite only)
_FIELDS = {
    ImuSample: (('angular_velocity', 'angular velocity', 'angular_velocity'),
                ('linear_acceleration', 'linear acceleration', 'acceleration'),
                ('orientation', 'orientation', 'orientation'),
                ('orientation_covariance', 'orientation covariance', None),
                ('angular_velocity_covariance', 'angular velocity covariance', None),
                ('linear_acceleration_covariance', 'linear acceleration covariance', None)),
    PoseSample: (('position', 'position', 'position'), ('orientation', 'orientation', 'quaternion')),
    OdometrySample: (('position', 'position', 'position'), ('velocity', 'velocity', 'velocity'),
                     ('orientation', 'orientation', 'quaternion')),
    Setpoint: (('p_d', 'p_d', 'position'), ('q_d', 'q_d', 'quaternion'), ('v_d', 'v_d', 'velocity'),
               ('Omega_d', 'Omega_d', 'angular_velocity'), ('a_d', 'a_d', 'acceleration'),
               ('Omega_d_dot', 'Omega_d_dot', 'angular_acceleration')),
}
# the quantity of a StampedVector by topic
_VECTORS = {C.THRUST_COMMAND.name: ('thrust', 'acceleration'), C.ESO_DISTURBANCE.name: ('disturbance', 'force'),
            C.TORQUE_COMMAND.name: ('torque', None)}


@dataclass(frozen=True)
class InputLimits:
    """Per-quantity magnitude bounds (SI, see LIMITS_SCHEMA); check() tells why a record is no measurement."""
    position_m: float
    velocity_m_s: float
    acceleration_m_s2: float
    angular_velocity_rad_s: float
    angular_acceleration_rad_s2: float
    force_n: float
    quaternion_norm_tolerance: float

    def check(self, topic: str, rec) -> str | None:
        """None when every value of rec (a record decoded from topic) is finite and within its bound,
        else the first offence, e.g. 'position.z beyond 1000 m (input_limits.position_m)'."""
        if type(rec) is StampedVector:
            label, quantity = _VECTORS.get(topic, ('vector', None))
            return self._vector(label, rec.vector, quantity)
        for attr, label, quantity in _FIELDS.get(type(rec), ()):
            v = getattr(rec, attr)
            why = self._quaternion(label, v, quantity == 'orientation') if quantity in ('quaternion', 'orientation') \
                else self._vector(label, v, quantity)
            if why is not None:
                return why
        return None

    def _vector(self, label: str, v, quantity: str | None) -> str | None:
        unit, key = _QUANTITIES[quantity] if quantity is not None else ('', '')
        bound = getattr(self, key) if key else _FLOAT_MAX
        for x in v:                          # the common case: every value in range (NaN fails it too)
            if not -bound <= x <= bound:
                break
        else:
            return None
        for i, x in enumerate(v):
            x = float(x)
            if not math.isfinite(x):
                return f'non-finite {label}'
            if abs(x) > bound:
                return f'{label}.{_AXES[i]} beyond {bound:g} {unit} (input_limits.{key})'
        return None

    def _quaternion(self, label: str, q, may_be_zero: bool) -> str | None:
        for x in q:
            if not math.isfinite(float(x)):
                return f'non-finite {label}'
        if may_be_zero and not any(q):
            return None
        n = math.sqrt(math.fsum(float(x) * float(x) for x in q))
        if not abs(n - 1.0) <= self.quaternion_norm_tolerance:
            return (f'{label} quaternion norm off 1 by more than {self.quaternion_norm_tolerance:g} '
                    f'(input_limits.quaternion_norm_tolerance)')
        return None


def load_input_limits(path=None) -> InputLimits:
    """config/control.yaml's input_limits (or those of the control config at path)."""
    p = config_path(str(path or 'control.yaml'))
    cfg = load_config(p, {'input_limits': LIMITS_SCHEMA}, allow_extra=True)['input_limits']
    return InputLimits(**{f.name: cfg[f.name] for f in fields(InputLimits)})


def first_non_finite(rec) -> str | None:
    """The name of the first non-finite value a record would publish (None: all finite)."""
    if type(rec) is ActuatorCommand:
        for name, v in rec.values.items():
            if not math.isfinite(float(v)):
                return name
        return None
    if type(rec) is HealthStatus:
        return None
    for name, v in zip(rec._fields, rec):
        if isinstance(v, np.ndarray):
            if not np.all(np.isfinite(v)):
                return name
        elif isinstance(v, tuple):
            for x in v:
                if not math.isfinite(x):
                    return name
        elif isinstance(v, float) and not math.isfinite(v):
            return name
    return None
