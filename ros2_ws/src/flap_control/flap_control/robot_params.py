"""The few robot properties the controllers need, read from the robot's config (the
config/robot.yaml layout) through a small schema of our own:

- mass_kg: total mass (sum of robot.multibody.bodies[*].mass), kg
- g_m_s2: |robot.physics.gravity|, m/s^2
- f_hover_hz, f_min_hz, f_max_hz: robot.flight.f_hover and robot.flight.frequency_band (Hz), found
  by the simulator's trim study (docs/model.md section 1: about 19 Hz here, not the paper's 11 Hz).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from flap_msgs_py.config import Field, check_flight_block, load_config, robot_file

_ANY = Field(object)
ROBOT_PARAMS_SCHEMA = {
    'name': Field(str, default='robot'),
    'physics': {'gravity': Field(list, length=3, item=Field(float, unit='m/s^2')), '*': _ANY},
    'multibody': {'bodies': Field(list, item={'name': Field(str), 'mass': Field(float, unit='kg', range=(0.0, 10.0)),
                                              '*': _ANY}), '*': _ANY},
    'flight': {'f_hover': Field(float, unit='Hz', range=(0.1, 200.0)),
               'frequency_band': Field(list, length=2, item=Field(float, unit='Hz', range=(0.0, 200.0))),
               '*': _ANY},
    '*': _ANY,
}


@dataclass(frozen=True)
class RobotParams:
    name: str
    mass_kg: float
    g_m_s2: float
    f_hover_hz: float
    f_min_hz: float
    f_max_hz: float
    source: str = ''           # the robot config file (the allocation is read from it)


def load_robot_params(robot: str | Path | RobotParams | None = None) -> RobotParams:
    """RobotParams of a robot config (name or path); a RobotParams passes through."""
    if isinstance(robot, RobotParams):
        return robot
    mass_override = None
    if hasattr(robot, 'source') and hasattr(robot, 'total_mass_kg'):     # flap_sim RobotDescription
        mass_override = float(robot.total_mass_kg() if callable(robot.total_mass_kg) else robot.total_mass_kg)
        robot = robot.source
    path = robot_file(robot)
    schema = dict(ROBOT_PARAMS_SCHEMA)
    if mass_override is not None:
        schema['multibody'] = _ANY
    cfg = load_config(path, schema, section='robot')
    lo, hi = cfg['flight']['frequency_band']
    f0 = cfg['flight']['f_hover']
    check_flight_block(path, f0, (lo, hi))
    g = math.sqrt(sum(x * x for x in cfg['physics']['gravity']))
    mass = mass_override if mass_override is not None else sum(b['mass'] for b in cfg['multibody']['bodies'])
    return RobotParams(cfg['name'], mass, g, f0, lo, hi, str(path))
