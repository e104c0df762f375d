"""Reference tasks of docs/model.md section 5, defined in config/tasks.yaml and chosen by name.

Attitude tasks (kind 'attitude'): R_d(t) (body->world), Omega_d(t) (rad/s, body of R_d) and
Omega_d_dot(t) (rad/s^2), starting at R0 (identity in the benchmarks). Profiles:
- constant_rate: Omega_d = omega_d_rad_s, R_d = R0 exp(t hat(Omega_d))           (a, b1, b2, c)
- cosine_rate:   Omega_d = amplitude cos(w t) axis (fixed axis) so
                 R_d = R0 exp(hat(axis) amplitude sin(w t) / w)                   (d)
- euler_steps:   R_d = R0 Rz(yaw) Ry(pitch) Rx(roll) of entry floor(t / period), Omega_d = 0   (e)
Position tasks (kind 'position'): p_d(t), v_d(t), v_d_dot(t) (m, m/s, m/s^2, world ENU), relative to the
start point p0; d_T is the flight-mode direction (body). Profiles:
- circle:     p_d = (r - r cos wt, r sin wt, 0)                                 (v_circle, l_circle)
- lemniscate: p_d = (r - r cos(wt)/(1 + sin^2 wt), r sin(wt)/(1 + sin^2 wt), 0)
- steps:      p_d = waypoint i for t in (t_i, t_{i+1}]                          (p2p)
- hover:      p_d = 0
Velocities and accelerations are analytic except for the lemniscate (central differences, step h_s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flap_msgs_py.config import ConfigError, Field, config_path, load_config
from flap_msgs_py.conversions import rot_from_euler_zyx
from flap_msgs_py.errors import did_you_mean
from flap_msgs_py.so3 import expm_so3

VEC3 = Field(list, length=3, item=Field(float))

TASK_SCHEMA = {
    'kind': Field(str, choices=('attitude', 'position')),
    'profile': Field(str, choices=('constant_rate', 'cosine_rate', 'euler_steps', 'circle', 'lemniscate',
                                   'steps', 'hover')),
    'duration_s': Field(float, unit='s', range=(0.0, 3600.0)),
    'description': Field(str, default=''),
    'omega_d_rad_s': Field(list, length=3, item=Field(float, unit='rad/s'), default=None),
    'amplitude_rad_s': Field(float, unit='rad/s', default=0.0),
    'angular_freq_rad_s': Field(float, unit='rad/s', default=0.0),
    'axis': Field(list, length=3, item=Field(float), default=None),
    'step_period_s': Field(float, unit='s', range=(1e-3, None), default=2.0),
    'euler_zyx_rad': Field(list, item=Field(list, length=3, item=Field(float, unit='rad')), default=None),
    'radius_m': Field(float, unit='m', default=0.0),
    'waypoints_m': Field(list, item=Field(list, length=3, item=Field(float, unit='m')), default=None),
    'switch_times_s': Field(list, item=Field(float, unit='s'), default=None),
    'd_T': Field(list, length=3, item=Field(float), default=[1.0, 0.0, 0.0]),
    'h_s': Field(float, unit='s', range=(1e-6, 0.1), default=1e-4),
}
TASKS_FILE_SCHEMA = {'tasks': {'*': TASK_SCHEMA}}

ATTITUDE_TASKS = ('a', 'b1', 'b2', 'c', 'd', 'e')
POSITION_TASKS = ('v_circle', 'l_circle', 'lemniscate', 'p2p')


def load_tasks(path=None) -> dict:
    """All task specs of config/tasks.yaml (validated) as {name: dict}."""
    return load_config(config_path(path or 'tasks.yaml'), TASKS_FILE_SCHEMA)['tasks']


@dataclass
class AttitudeSetpoint:
    R_d: np.ndarray
    Omega_d: np.ndarray
    Omega_d_dot: np.ndarray


@dataclass
class PositionSetpoint:
    p_d: np.ndarray
    v_d: np.ndarray
    v_d_dot: np.ndarray


@dataclass
class Task:
    """A task instance: spec + its start (R0 for attitude, p0 for position). t_s is time since start."""

    name: str
    spec: dict
    R0: np.ndarray = field(default_factory=lambda: np.eye(3))
    p0: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def kind(self) -> str:
        return self.spec['kind']

    @property
    def duration_s(self) -> float:
        return self.spec['duration_s']

    @property
    def d_T(self) -> np.ndarray:
        return np.asarray(self.spec['d_T'], dtype=float)

    # ---------------------------------------------------------------- attitude
    def attitude(self, t_s: float) -> AttitudeSetpoint:
        s = self.spec
        prof = s['profile']
        if prof == 'constant_rate':
            w = np.asarray(s['omega_d_rad_s'], dtype=float)
            return AttitudeSetpoint(self.R0 @ expm_so3(w * t_s), w.copy(), np.zeros(3))
        if prof == 'cosine_rate':
            a = np.asarray(s['axis'], dtype=float)
            A, om = s['amplitude_rad_s'], s['angular_freq_rad_s']
            Rd = self.R0 @ expm_so3(a * (A * math.sin(om * t_s) / om))
            return AttitudeSetpoint(Rd, a * A * math.cos(om * t_s), -a * A * om * math.sin(om * t_s))
        if prof == 'euler_steps':
            steps = s['euler_zyx_rad']
            i = min(max(int(t_s // s['step_period_s']), 0), len(steps) - 1)
            roll, pitch, yaw = steps[i]
            return AttitudeSetpoint(self.R0 @ rot_from_euler_zyx(roll, pitch, yaw), np.zeros(3), np.zeros(3))
        raise ValueError(f'task {self.name!r}: profile {prof!r} is not an attitude profile')

    # ---------------------------------------------------------------- position
    def _p(self, t_s: float) -> np.ndarray:
        s = self.spec
        prof = s['profile']
        r, w = s['radius_m'], s['angular_freq_rad_s']
        if prof == 'circle':
            return np.array([r - r * math.cos(w * t_s), r * math.sin(w * t_s), 0.0])
        if prof == 'lemniscate':
            sn, cs = math.sin(w * t_s), math.cos(w * t_s)
            d = 1.0 + sn * sn
            return np.array([r - r * cs / d, r * sn / d, 0.0])
        if prof == 'steps':
            i = 0
            for k, ts in enumerate(s['switch_times_s']):
                if t_s > ts:
                    i = k + 1
            return np.asarray(s['waypoints_m'][i], dtype=float)
        if prof == 'hover':
            return np.zeros(3)
        raise ValueError(f'task {self.name!r}: profile {prof!r} is not a position profile')

    def position(self, t_s: float) -> PositionSetpoint:
        s = self.spec
        prof = s['profile']
        p = self._p(t_s)
        if prof == 'circle':
            r, w = s['radius_m'], s['angular_freq_rad_s']
            v = np.array([r * w * math.sin(w * t_s), r * w * math.cos(w * t_s), 0.0])
            a = np.array([r * w * w * math.cos(w * t_s), -r * w * w * math.sin(w * t_s), 0.0])
        elif prof == 'lemniscate':
            h = s['h_s']
            pp, pm = self._p(t_s + h), self._p(t_s - h)
            v = (pp - pm) / (2.0 * h)
            a = (pp - 2.0 * p + pm) / (h * h)
        else:
            v, a = np.zeros(3), np.zeros(3)
        return PositionSetpoint(self.p0 + p, v, a)


def make_task(name: str, R0=None, p0=None, path=None) -> Task:
    """The task `name` of config/tasks.yaml, starting at R0 (attitude) / p0 (position, m)."""
    tasks = load_tasks(path)
    if name not in tasks:
        raise ConfigError(f'{config_path(path or "tasks.yaml")}: unknown task {name!r}{did_you_mean(name, tasks)}. '
                          f'Fix: use one of {sorted(tasks)}')
    spec = tasks[name]
    _check_spec(name, spec)
    return Task(name, spec, np.eye(3) if R0 is None else np.asarray(R0, dtype=float),
                np.zeros(3) if p0 is None else np.asarray(p0, dtype=float))


def _check_spec(name: str, s: dict) -> None:
    need = {'constant_rate': ['omega_d_rad_s'], 'cosine_rate': ['axis'], 'euler_steps': ['euler_zyx_rad'],
            'steps': ['waypoints_m', 'switch_times_s'], 'circle': [], 'lemniscate': [], 'hover': []}[s['profile']]
    for key in need:
        if s.get(key) is None:
            raise ConfigError(f'tasks.yaml: key {"tasks." + name + "." + key!r}: missing for profile {s["profile"]!r}. '
                              f'Fix: add {key}')
    if s['profile'] == 'steps' and len(s['waypoints_m']) != len(s['switch_times_s']) + 1:
        raise ConfigError(f'tasks.yaml: key {"tasks." + name + ".waypoints_m"!r}: needs one more entry than '
                          f'switch_times_s. Fix: list len(switch_times_s) + 1 waypoints')
    if s['profile'] in ('cosine_rate',) and s['angular_freq_rad_s'] <= 0.0:
        raise ConfigError(f'tasks.yaml: key {"tasks." + name + ".angular_freq_rad_s"!r}: must be > 0. Fix: give w in rad/s')
