"""Actuation allocation (docs/model.md section 4.7): torque command -> actuator commands, per robot.

The mapping is data: the `allocation:` block of the robot's config (config/robot.yaml,
config/robots/<name>.yaml), with named channels and the actuator commands they feed:

    channel c:   u_c = clip(gain_c tau[axis_c], +-limit_c)            (tau in N m, body FLU)
    output a:    a   = clip(sum_c weight_ac u_c + trim_a, +-limit_a)   (the actuator command's unit)

    allocation:
      channels:
        pitch: {axis: y, gain: 1.0, limit: 0.7}
      outputs:
        wing_bias_left: {mix: {pitch: 1.0}, trim: 0.0, limit: 0.7853981634}

The gains carry the signs. An axis no channel answers is not actuated (the hummingbird's yaw).
config/control.yaml attitude_node.allocation changes channels per robot name ({ROBOT: {CHANNEL:
{gain, limit}}}; the gain set 'xwing_sim' scales the X-wing's pitch and yaw gains this way).
Every output must be an actuator command the robot listens to (its drives' command names).
The schema and both robots' mappings: README flap_control ("Allocation").
"""
from __future__ import annotations

from dataclasses import dataclass

from flap_msgs_py.config import ConfigError, Field, load_config, robot_file, validate
from flap_msgs_py.errors import did_you_mean
from flap_msgs_py.mixing import clip as _clip
from flap_msgs_py.mixing import wing_biases

AXES = {'x': 0, 'y': 1, 'z': 2}
CHANNEL = {'axis': Field(str, choices=tuple(AXES), doc='body axis whose torque the channel answers'),
           'gain': Field(float, doc='command units per N m of torque (the sign maps the actuator direction)'),
           'limit': Field(float, range=(0.0, None), doc='|u_c| limit, command units')}
OUTPUT = {'mix': Field(dict, doc='{channel: weight}'),
          'trim': Field(float, default=0.0, doc='value at zero torque, command units'),
          'limit': Field(float, range=(0.0, None), doc='|command| limit, command units')}
SCHEMA = {'channels': {'*': CHANNEL}, 'outputs': {'*': OUTPUT}}
OVERRIDE = {'gain': Field(float, default=None), 'limit': Field(float, range=(0.0, None), default=None)}
FIX = 'see README flap_control (Allocation) for the schema'


@dataclass(frozen=True)
class Channel:
    name: str
    axis: int
    gain: float
    limit: float


@dataclass(frozen=True)
class Output:
    name: str
    mix: tuple          # ((channel index, weight), ...) in the file's order
    trim: float
    limit: float


class Allocation:
    """Torque -> channel commands -> actuator commands (see the module docstring)."""

    def __init__(self, channels: tuple, outputs: tuple):
        self.channels = channels
        self.outputs = outputs

    def commands(self, tau) -> tuple:
        """The channel commands u_c for the torque tau (3,) N m, in channel order."""
        return tuple(_clip(c.gain * float(tau[c.axis]), c.limit) for c in self.channels)

    def __call__(self, tau) -> dict:
        """{actuator command name: value} for the torque tau (N m, body)."""
        u = self.commands(tau)
        out = {}
        for o in self.outputs:
            acc = None
            for i, w in o.mix:
                term = w * u[i]
                acc = term if acc is None else acc + term
            out[o.name] = _clip((acc if acc is not None else 0.0) + o.trim, o.limit)
        return out

    def neutral(self) -> dict:
        """The outputs at zero torque (their trims)."""
        return {o.name: _clip(o.trim, o.limit) for o in self.outputs}

    @property
    def output_names(self) -> tuple:
        return tuple(o.name for o in self.outputs)

    @staticmethod
    def biases(pitch_cmd: float, yaw_cmd: float, bias_limit: float) -> tuple[float, float]:
        """The X-wing's bias table (flap_msgs_py.mixing.wing_biases): left = pitch - yaw, right = pitch + yaw."""
        return wing_biases(pitch_cmd, yaw_cmd, bias_limit)


def robot_commands(raw: dict) -> list:
    """The actuator-command names a robot config's drives listen to (flap_sim.robot's layout)."""
    drives = raw.get('drives') or {}
    names = []
    for c in drives.get('cranks') or []:
        names.append(c.get('command'))
        names += [(c.get(k) or {}).get('command') for k in ('mean_offset', 'amplitude_offset')]
    names += [s.get('command') for s in drives.get('servos') or []]
    return [n for n in dict.fromkeys(names) if n]


def load_allocation(robot=None, overrides: dict | None = None) -> Allocation:
    """The Allocation of a robot config (name, path, or an object with `.source`, e.g. RobotParams),
    with control.yaml's attitude_node.allocation changes for this robot's name applied. A missing or
    misspelt block, channel, output or command name is a ConfigError naming file, key, value and fix."""
    if hasattr(robot, 'source') and robot.source:
        robot = robot.source
    path = robot_file(robot)
    src = str(path)
    raw = load_config(path, {'name': Field(str), 'allocation': Field(dict, default=None), '*': Field(object)},
                      section='robot')
    if raw['allocation'] is None:
        raise ConfigError(f"{src}: key 'robot.allocation': missing: the controllers cannot map torque onto this "
                          f"robot's actuators. Fix: add an allocation: block (channels, outputs; {FIX})")
    spec = validate(raw['allocation'], SCHEMA, src, 'robot.allocation')
    ch = {n: dict(c) for n, c in spec['channels'].items()}
    for rname, changes in (overrides or {}).items():
        if rname != raw['name']:
            continue
        where = f"attitude_node.allocation.{rname}"
        if not isinstance(changes, dict):
            raise ConfigError(f"config/control.yaml: key {where!r}: expected {{CHANNEL: {{gain, limit}}}}, got "
                              f"{changes!r}. Fix: write e.g. {{pitch: {{gain: 0.25}}}}")
        for cname, change in changes.items():
            if cname not in ch:
                raise ConfigError(f"config/control.yaml: key '{where}.{cname}': robot {rname!r} ({src}) has no "
                                  f"allocation channel {cname!r}{did_you_mean(cname, ch)}. Fix: use one of {sorted(ch)}")
            c = validate(change, OVERRIDE, 'config/control.yaml', f'{where}.{cname}')
            ch[cname].update({k: v for k, v in c.items() if v is not None})
    if not ch:
        raise ConfigError(f"{src}: key 'robot.allocation.channels': empty. Fix: name at least one channel ({FIX})")
    index = {n: i for i, n in enumerate(ch)}
    channels = tuple(Channel(n, AXES[c['axis']], float(c['gain']), float(c['limit'])) for n, c in ch.items())
    known = robot_commands(raw)
    outputs = []
    for oname, o in spec['outputs'].items():
        key = f"robot.allocation.outputs.{oname}"
        if oname not in known:
            raise ConfigError(f"{src}: key '{key}': {oname!r} is not an actuator command of this robot"
                              f"{did_you_mean(oname, known)}. Fix: use one of {known} (robot.drives)")
        mix = []
        for cname, w in o['mix'].items():
            if cname not in index:
                raise ConfigError(f"{src}: key '{key}.mix.{cname}': no channel {cname!r}{did_you_mean(cname, index)}. "
                                  f"Fix: use one of {sorted(index)} (robot.allocation.channels)")
            mix.append((index[cname], float(validate({'w': w}, {'w': Field(float)}, src, f'{key}.mix')['w'])))
        outputs.append(Output(oname, tuple(mix), float(o['trim']), float(o['limit'])))
    if not outputs:
        raise ConfigError(f"{src}: key 'robot.allocation.outputs': empty. Fix: map the channels onto actuator "
                          f"commands {known} ({FIX})")
    return Allocation(channels, tuple(outputs))

