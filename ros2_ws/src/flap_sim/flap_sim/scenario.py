"""Scenarios (config/scenarios/*.yaml) and simulator settings (config/sim.yaml), schema-checked.

A scenario names the robot, duration, seed, pacing (for sim_node), ground, sensor noise, start
state, fixed-body mode, wind, open-loop commands (initial values and timed steps) and the
controllers (task, attitude_controller, trajectory_controller: empty = open loop).

    sc = load_scenario('hover_open_loop')          # config/scenarios/hover_open_loop.yaml, or a path
    sc = load_scenario('hover_open_loop', duration_s=2.0, seed=3)
"""
from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

from flap_msgs_py.config import ConfigError, Field, config_path, load_config, read_yaml, validate

from .sensors import IMU_SCHEMA, MOCAP_SCHEMA
from .wind import WIND_SCHEMA

PACING_MODES = ('realtime', 'lockstep', 'free')
PUBLISH_SCHEMA = {k: Field(float, unit='Hz', range=(0.0, 100000.0)) for k in (
    'clock', 'joint_states', 'aero_wrench', 'aero_elements', 'aero_markers', 'induced_velocity',
    'ground_truth', 'status', 'tf')}
SIM_SCHEMA = {
    'sensors': {'mocap': MOCAP_SCHEMA, 'imu': IMU_SCHEMA},
    'publish': PUBLISH_SCHEMA,
    'end': {
        'max_speed': Field(float, unit='m/s', range=(0.0, None)),
        'max_rate': Field(float, unit='rad/s', range=(0.0, None)),
        'max_distance': Field(float, unit='m', range=(0.0, None)),
    },
    'start_limits': {
        'max_position': Field(float, unit='m', range=(0.0, None), doc='|scenario.start.position|'),
        'max_speed': Field(float, unit='m/s', range=(0.0, None), doc='|scenario.start.velocity|'),
        'max_rate': Field(float, unit='rad/s', range=(0.0, None), doc='|scenario.start.angular_velocity|'),
    },
    'fixed_body_armature': Field(float, range=(0.0, None)),
    'marker_scale': Field(float, range=(0.0, None), doc='m of arrow per N'),
    'marker_per_strip': Field(bool, default=False, doc='one segment per strip instead of one arrow per surface'),
    'node': {
        'status_wait': Field(float, unit='s', range=(0.0, None), default=1.0,
                             doc="sim_node: the longest wait for a /flap/sim/status subscriber while no recorder is in the graph"),
        'realtime_priority': Field(int, range=(0, 99), default=5,
                                   doc='sim_node: SCHED_FIFO priority in realtime pacing (0 = normal scheduling)'),
        'lag_warning': Field(float, unit='s', range=(0.0, None), default=0.1,
                             doc='sim_node, realtime pacing: warn (at most once a second) when the simulation is this far '
                                 'behind the wall clock; 0 = never'),
    },
}
_STEP = {'t': Field(float, unit='s', range=(0.0, None)), 'values': Field(dict, item=Field(float))}
SCENARIO_SCHEMA = {
    'name': Field(str),
    'description': Field(str, default=''),
    'robot': Field(str, default='default'),
    'duration': Field(float, unit='s', range=(0.0, 1e6)),
    'seed': Field(int, range=(0, 2**63 - 1), default=0),
    'pacing': Field(str, choices=PACING_MODES, default='free'),
    'ground': {
        'enabled': Field(bool, default=True),
        'end_on_contact': Field(bool, default=True),
    },
    'sensor_noise': Field(bool, default=True),
    'start': {
        'position': Field(list, length=3, item=Field(float, unit='m'), default=[0.0, 0.0, 1.5]),
        'rpy': Field(list, length=3, item=Field(float, unit='rad'), default=[0.0, 0.0, 0.0],
                     doc='ZYX Euler angles roll, pitch, yaw'),
        'velocity': Field(list, length=3, item=Field(float, unit='m/s'), default=[0.0, 0.0, 0.0],
                          doc='world frame'),
        'angular_velocity': Field(list, length=3, item=Field(float, unit='rad/s'), default=[0.0, 0.0, 0.0],
                                  doc='body frame'),
        'flapping': Field(bool, default=True, doc='cranks start at their commanded frequency (no spin-up)'),
    },
    'fixed_body': Field(bool, default=False, doc='hold the root at the start pose, moving with the start velocity'),
    'wind': WIND_SCHEMA,
    'commands': Field(dict, item=Field(float), default={},
                      doc='initial actuator commands by name; a crank without one starts at the robot f_hover'),
    'command_steps': Field(list, item=_STEP, default=[]),
    'task': Field(str, default=''),
    'attitude_controller': Field(str, default=''),
    'trajectory_controller': Field(str, default=''),
    'strip_velocity': Field(str, choices=('', 'strip_point', 'wing_com_plus_offset'), default='',
                            doc="override of config/aero.yaml's strip_velocity ('' = keep)"),
    'publish': Field(dict, item=Field(float, unit='Hz', range=(0.0, 100000.0)), default={}),
}


@dataclass(frozen=True)
class Scenario:
    """A checked scenario (units SI; see SCENARIO_SCHEMA). `raw` holds every key."""
    name: str
    duration_s: float
    seed: int
    raw: dict = field(repr=False)
    source: Path | None = None

    def get(self, key, default=None):
        return self.raw.get(key, default)

    @property
    def closed_loop(self) -> bool:
        return bool(self.raw['attitude_controller'] or self.raw['trajectory_controller'])

    def with_(self, duration_s: float | None = None, seed: int | None = None, **raw_changes) -> 'Scenario':
        """A copy with a new duration, seed or raw keys (checked again)."""
        raw = copy.deepcopy(self.raw)
        if duration_s is not None:
            raw['duration'] = float(duration_s)
        if seed is not None:
            raw['seed'] = int(seed)
        raw.update(raw_changes)
        return scenario_from_dict(raw, source=str(self.source or '<scenario>'))


def _with_sections(data, schema):
    """Missing optional sections (nested schemas whose fields all have defaults) become {}."""
    if not isinstance(data, dict):
        return data
    out = dict(data)
    for k, spec in schema.items():
        if isinstance(spec, dict):
            out[k] = _with_sections(out.get(k, {}) if out.get(k) is not None else {}, spec)
    return out


def scenario_from_dict(data: dict, source: str = '<scenario>') -> Scenario:
    """Check a scenario mapping (the contents of a file's `scenario:` section); sections whose keys
    all have defaults (start, ground, wind) may be left out."""
    raw = validate(_with_sections(data, SCENARIO_SCHEMA), SCENARIO_SCHEMA, source, 'scenario')
    for i, st in enumerate(raw['command_steps']):
        if not st['values']:
            raise ConfigError(f'{source}: key scenario.command_steps[{i}].values: empty. Fix: give name: value pairs')
    for k in raw['publish']:
        if k not in PUBLISH_SCHEMA:
            raise ConfigError(f'{source}: key scenario.publish.{k}: unknown topic rate. Fix: one of {sorted(PUBLISH_SCHEMA)}')
    return Scenario(raw['name'], raw['duration'], raw['seed'], raw, Path(source) if source[0] != '<' else None)


def load_scenario(name_or_path, duration_s: float | None = None, seed: int | None = None) -> Scenario:
    """Read a scenario by name (config/scenarios/) or path; optional duration/seed overrides."""
    if isinstance(name_or_path, Scenario):
        sc = name_or_path
    elif isinstance(name_or_path, dict):
        sc = scenario_from_dict(name_or_path)
    else:
        path = config_path(name_or_path, 'scenarios')
        data = read_yaml(path)
        if not isinstance(data, dict) or 'scenario' not in data:
            raise ConfigError(f'{path}: key scenario: missing required section. Fix: add a top-level scenario: mapping')
        sc = scenario_from_dict(data['scenario'], str(path))
    if duration_s is not None or seed is not None:
        sc = sc.with_(duration_s=duration_s, seed=seed)
    return sc


_START_LIMITS = (('position', 'max_position', 'm'), ('velocity', 'max_speed', 'm/s'),
                 ('angular_velocity', 'max_rate', 'rad/s'))


def check_start_state(sc: Scenario, limits: dict, settings_file: str | None = None) -> None:
    """ConfigError (one line: file, key, value, fix) when the scenario's start state is beyond the
    settings' start_limits (config/sim.yaml `start_limits`): MuJoCo would reset such a state at the
    first step or the run end at once."""
    import math
    settings_file = settings_file or str(config_path('sim.yaml'))
    start = sc.raw['start']
    for key, limit, unit in _START_LIMITS:
        v = [float(x) for x in start[key]]
        mag = math.sqrt(sum(x * x for x in v))
        if not mag <= limits[limit]:
            src = sc.source or '<scenario>'
            raise ConfigError(f"{src}: key 'scenario.start.{key}': {v} has magnitude {mag:g} {unit}, beyond "
                              f"sim.start_limits.{limit} = {limits[limit]:g} {unit} ({settings_file}). Fix: start "
                              f"within {limits[limit]:g} {unit} (or raise start_limits.{limit} in {settings_file})")


def load_sim_settings(path: str | os.PathLike | None = None, scenario: Scenario | None = None) -> dict:
    """config/sim.yaml (checked), with the scenario's publish overrides applied."""
    cfg = load_config(config_path(str(path or 'sim.yaml')), SIM_SCHEMA, section='sim')
    if scenario is not None:
        cfg['publish'] = dict(cfg['publish'], **scenario.raw['publish'])
    return cfg
