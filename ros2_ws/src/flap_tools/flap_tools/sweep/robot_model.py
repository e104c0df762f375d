"""Per-run changes of the simulated robot (the `robot_model.*` paths of a sweep spec).

The simulator reads a robot by name or by path (flap_sim.robot.robot_file), so a run with a changed
robot gets its own robot file: the scenario's robot description with the changes applied, written
into the run's folder, and the scenario's `robot` pointing at it. The controllers are built with the
nominal robot, so the change is a model error the controllers do not know about.

- `mass_scale` (1): every body's mass and inertia times the factor (same shape and centre of mass,
  uniformly denser or lighter material), i.e. a relative mass error of mass_scale - 1.
- any other key: a dotted path into the robot file's `robot:` section (e.g. flight.f_hover). In a
  list of named items (bodies, surfaces, servos, cranks) the next key is an item's `name`:
  `surfaces.rudder.scale` (the rudder's size factor), `multibody.bodies.rudder.pos` (its hinge,
  i.e. its arm below the centre of mass).
"""
from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

import yaml

from flap_msgs_py.config import ConfigError, Field, read_yaml, validate
from flap_msgs_py.errors import did_you_mean

from flap_tools.sweep.paths import set_path

MASS_SCALE = 'mass_scale'
# The units flap_sim.robot's body schema declares for these keys (SI numbers in the written file).
_MASS = Field(float, unit='kg')
_INERTIA = Field(list, item=Field(float, unit='kg m^2'))


def changed_robot(robot: str, changes: Mapping[str, Any]) -> dict:
    """The robot file's content (with its `robot:` section) for robot name/path `robot`, changed."""
    from flap_sim.robot import robot_file

    path = robot_file(robot or None)
    data = copy.deepcopy(read_yaml(path))
    section = data.get('robot') if isinstance(data, dict) else None
    if not isinstance(section, dict):
        raise ConfigError(f'{path}: key robot: missing section. Fix: a robot file has a top-level robot: mapping')
    for key, value in _flatten(changes):
        if key == MASS_SCALE:
            scale = float(value)
            if not scale > 0:
                raise ConfigError(f'robot_model.mass_scale: {scale} is not positive. Fix: give a factor > 0')
            bodies = section.get('multibody', {}).get('bodies') or []
            if not bodies:
                raise ConfigError(f'{path}: robot_model.mass_scale needs robot.multibody.bodies (source: spec). '
                                  f'Fix: sweep the masses of an MJCF/URDF robot in its own file')
            for i, b in enumerate(bodies):
                # Values may carry units ("0.022 kg"): read them as the robot schema declares them.
                where = f'robot.multibody.bodies[{i}]'
                b['mass'] = validate({'mass': b['mass']}, {'mass': _MASS}, str(path), where)['mass'] * scale
                if 'inertia' in b:
                    inertia = validate({'inertia': b['inertia']}, {'inertia': _INERTIA}, str(path), where)['inertia']
                    b['inertia'] = [x * scale for x in inertia]
        else:
            _set_key(section, key, value, str(path))
    return data


def _set_key(section: dict, key: str, value: Any, src: str) -> None:
    """section[a][b]... = value for key 'a.b...'; in a list of named mappings a key picks the item by name."""
    parts = key.split('.')
    node: Any = section
    for i, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            names = [x.get('name') for x in node if isinstance(x, dict)]
            if part not in names:
                raise ConfigError(f"{src}: robot_model.{key}: {'.'.join(parts[:i])!r} has no item named {part!r}"
                                  f"{did_you_mean(part, names)}. Fix: use one of {names}")
            node = node[names.index(part)]
            continue
        nxt = node.get(part) if isinstance(node, dict) else None
        if isinstance(nxt, (list, dict)):
            node = nxt
            continue
        set_path(node, '.'.join(parts[i:]), value, src, 'robot_model')
        return
    if isinstance(node, list):
        raise ConfigError(f"{src}: robot_model.{key}: {'.'.join(parts[:-1])!r} is a list; {parts[-1]!r} would "
                          f"replace a whole item. Fix: address a key inside the item ({key}.KEY)")
    set_path(node, parts[-1], value, src, 'robot_model')


def _flatten(tree: Mapping, prefix: str = ''):
    for k, v in tree.items():
        name = f'{prefix}.{k}' if prefix else str(k)
        if isinstance(v, Mapping):
            yield from _flatten(v, name)
        else:
            yield name, v


def write_changed_robot(robot: str, changes: Mapping[str, Any], out_dir: str | Path) -> Path:
    """Write the changed robot into out_dir/robot_model.yaml; returns its path."""
    data = changed_robot(robot, changes)
    p = Path(out_dir) / 'robot_model.yaml'
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text('# written by flap sweep: the scenario robot with this run\'s robot_model changes\n'
                 + yaml.safe_dump(data, sort_keys=False))
    return p
