"""Generic robot description: a multibody plus aerodynamic surfaces, drives and passive hinges.

A robot is data (config/robot.yaml, config/robots/<name>.yaml), never a code path:

- `multibody`: bodies built with mujoco.MjSpec from the config (`source: spec`), or an existing MJCF /
  URDF file that MuJoCo loads (`source: mjcf|urdf`, `file:`); `root` names the body that gets the
  free joint (or is held in fixed-body mode).
- `surfaces`: aerodynamic surfaces attached to named bodies, each with its strip table, placement in
  the body frame and its role in the wing-tail interaction (induced flow: produce, receive at a
  distance, both or none).
- `passive_hinges`: joints with a torsional spring about a servo-set bias and stoppers +-stop about it.
- `drives`: cranks (stroke phi = A sin(theta) + mean, theta' = 2 pi f, f slew-limited from a command)
  and servos (`spring_bias`: moves passive hinges' spring equilibrium; `position`: PD servo on a
  joint; `torque`: the command is the joint torque), each named by the actuator-command joint name
  it listens to.

`load_robot(name_or_path)` reads and checks a description (a bad file names the key and the fix);
`build_spec(robot, ...)` / `build_model(robot, ...)` make the MuJoCo model. Adding a robot needs a
new YAML file only. Frames: body frames as in the file; world ENU; angles in radians.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from flap_msgs_py.config import (ConfigError, Field, check_flight_block, config_dir, config_path, load_config, robot_file,
                                 validate)

MESH_DIR = Path(__file__).resolve().parent / 'meshes'
INDUCED_ROLES = ('produce', 'receive', 'both', 'none')
SERVO_KINDS = ('spring_bias', 'position', 'torque')

_VEC3 = Field(list, length=3, item=Field(float))
_BODY = {
    'name': Field(str),
    'parent': Field(str, doc="parent body name, or 'world' for the root"),
    'pos': Field(list, length=3, item=Field(float, unit='m'), default=[0.0, 0.0, 0.0]),
    'rotation': Field(list, length=4, item=Field(float), default=[0.0, 0.0, 1.0, 0.0],
                      doc='axis x, y, z and angle (rad) of the body frame in its parent'),
    'mass': Field(float, unit='kg', range=(1e-9, 100.0)),
    'com': Field(list, length=3, item=Field(float, unit='m')),
    'inertia': Field(list, length=6, item=Field(float, unit='kg m^2'),
                     doc='[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the com, body axes'),
    'joint': Field(dict, default=None, item=None),
    'mesh': Field(str, default=''),
    'rgba': Field(list, length=4, item=Field(float, range=(0.0, 1.0)), default=[0.7, 0.7, 0.7, 1.0]),
    'collision': Field(bool, default=False, doc='collide with the ground (convex hull of the mesh)'),
}
_JOINT = {
    'name': Field(str),
    'axis': Field(list, length=3, item=Field(float), doc='hinge axis in the PARENT frame (as the proto)'),
    'damping': Field(float, unit=None, range=(0.0, None), default=0.0, doc='N m s/rad'),
    'armature': Field(float, unit='kg m^2', range=(0.0, None), default=0.0),
}
_HINGE = {
    'joint': Field(str),
    'stiffness': Field(float, unit='N m/rad', range=(0.0, None)),
    'stop': Field(float, unit='rad', range=(0.0, math.pi)),
    'stop_timeconst': Field(float, unit='s', range=(1e-6, 1.0), default=0.002,
                            doc="stopper stiffness as MuJoCo's solref time constant (>= 2 timesteps)"),
    'bias_servo': Field(str, default=''),
    'bias_sign': Field(float, choices=(-1.0, 1.0), default=1.0),
}
_CRANK_JOINT = {
    'joint': Field(str),
    'sign': Field(float, choices=(-1.0, 1.0), default=1.0),
    'offset': Field(float, unit='rad', range=(-math.pi, math.pi), default=0.0),
}
_CRANK = {
    'name': Field(str),
    'command': Field(str, doc='actuator-command name of the frequency (Hz)'),
    'amplitude': Field(float, unit='rad', range=(0.0, math.pi)),
    'mean': Field(float, unit='rad', range=(-math.pi, math.pi)),
    'frequency_range': Field(list, length=2, item=Field(float, unit='Hz', range=(0.0, 1000.0))),
    'frequency_slew': Field(float, unit=None, range=(0.0, None), doc='Hz/s'),
    'kp': Field(float, unit='N m/rad', range=(0.0, None)),
    'kv': Field(float, unit=None, range=(0.0, None), doc='N m s/rad'),
    'joints': Field(list, item=_CRANK_JOINT),
    'mean_offset': Field(dict, default=None, item=None, doc='_CRANK_OFFSET: rad added to the stroke mean'),
    'amplitude_offset': Field(dict, default=None, item=None, doc='_CRANK_OFFSET: rad added to the amplitude'),
}
# A direct drive's input besides its frequency: sign * clip(command, range) rad added to the stroke mean or
# amplitude. (Cranks sharing a frequency command flap on one phase; per-wing frequencies would drift apart.)
_CRANK_OFFSET = {
    'command': Field(str, doc='actuator-command name'),
    'sign': Field(float, choices=(-1.0, 1.0), default=1.0),
    'range': Field(list, length=2, item=Field(float, unit='rad'), doc='[low, high] of the command (rad)'),
}
_SERVO = {
    'name': Field(str),
    'command': Field(str),
    'kind': Field(str, choices=SERVO_KINDS),
    'joint': Field(str, default=''),
    'range': Field(list, length=2, item=Field(float)),
    'slew': Field(float, unit='rad/s', range=(0.0, None), default=0.0, doc='0: no slew limit'),
    'kp': Field(float, unit='N m/rad', range=(0.0, None), default=0.0),
    'kv': Field(float, unit=None, range=(0.0, None), default=0.0),
    'initial': Field(float, default=0.0),
}
_SURFACE = {
    'name': Field(str),
    'body': Field(str),
    'table': Field(list, item=Field(str), doc='[X.npy, Y.npy] or [strips.csv], relative to config/'),
    'n_strips': Field(int, range=(1, 10000), default=0, doc='0: as many strips as table points'),
    'scale': Field(float, range=(1e-3, 100.0), default=1.0, doc='strip table size factor about the origin'),
    'origin': Field(list, length=3, item=Field(float, unit='m'), default=[0.0, 0.0, 0.0]),
    'span_axis': _VEC3,
    'chord_axis': _VEC3,
    'induced': Field(str, choices=INDUCED_ROLES, default='none'),
    'distance': Field(float, unit='m', range=(0.0, 100.0), default=0.0),
}
ROBOT_SCHEMA = {
    'name': Field(str),
    'description': Field(str, default=''),
    'physics': {
        'timestep': Field(float, unit='s', range=(1e-6, 0.1)),
        'integrator': Field(str, choices=('euler', 'implicitfast', 'implicit', 'rk4')),
        'substeps': Field(int, range=(1, 100), default=1,
                          doc='MuJoCo steps (each with its aerodynamics) per simulator step of timestep'),
        'gravity': Field(list, length=3, item=Field(float)),
    },
    'multibody': {
        'source': Field(str, choices=('spec', 'mjcf', 'urdf')),
        'file': Field(str, default=''),
        'root': Field(str),
        'bodies': Field(list, item=_BODY, default=[]),
    },
    'passive_hinges': Field(list, item=_HINGE, default=[]),
    'drives': {
        'cranks': Field(list, item=_CRANK, default=[]),
        'servos': Field(list, item=_SERVO, default=[]),
    },
    'surfaces': Field(list, item=_SURFACE),
    'imu_site': {
        'body': Field(str),
        'pos': Field(list, length=3, item=Field(float, unit='m'), default=[0.0, 0.0, 0.0]),
    },
    'flight': {
        'f_hover': Field(float, unit='Hz', range=(0.0, 1000.0)),
        'frequency_band': Field(list, length=2, item=Field(float, unit='Hz', range=(0.0, 1000.0))),
    },
    'allocation': Field(dict, default=None, item=None, doc='torque -> commands: flap_control.allocation checks it'),
}


# ---------------------------------------------------------------- typed description
@dataclass(frozen=True)
class CrankJoint:
    joint: str
    sign: float
    offset_rad: float


@dataclass(frozen=True)
class Crank:
    """Crank drive: phi = amplitude_rad sin(theta) + mean_rad; joint target = sign phi + offset_rad."""
    name: str
    command: str
    amplitude_rad: float
    mean_rad: float
    frequency_range_hz: tuple
    frequency_slew_hz_s: float
    kp: float
    kv: float
    joints: tuple
    mean_offset: 'CrankOffset | None' = None
    amplitude_offset: 'CrankOffset | None' = None

    @property
    def offsets(self) -> tuple:
        """(role, CrankOffset) of the offset inputs this crank has."""
        return tuple((k, o) for k, o in (('mean_offset', self.mean_offset), ('amplitude_offset', self.amplitude_offset)) if o)


@dataclass(frozen=True)
class CrankOffset:
    """A crank input added to its stroke mean or amplitude (rad): sign * clip(command, range)."""
    command: str
    sign: float
    range: tuple

    def value(self, commands: dict) -> float:
        lo, hi = self.range
        v = float(commands[self.command])
        return self.sign * (lo if v < lo else (hi if v > hi else v))


@dataclass(frozen=True)
class Servo:
    """Slew-limited servo listening to actuator command `command` (rad, or N m for kind 'torque')."""
    name: str
    command: str
    kind: str
    joint: str
    range: tuple
    slew_rad_s: float
    kp: float
    kv: float
    initial: float


@dataclass(frozen=True)
class PassiveHinge:
    """Torsional spring stiffness_n_m_rad about bias_sign * bias(servo), stoppers +-stop_rad about it."""
    joint: str
    stiffness_n_m_rad: float
    stop_rad: float
    bias_servo: str
    bias_sign: float
    stop_timeconst_s: float = 0.002


@dataclass(frozen=True)
class Surface:
    """An aerodynamic surface on `body`: strip table placed at origin_m with span/chord axes (body frame)."""
    name: str
    body: str
    table: tuple
    n_strips: int
    origin_m: tuple
    span_axis: tuple
    chord_axis: tuple
    induced: str
    distance_m: float
    scale: float = 1.0          # strip table size factor about the origin (span, chords, widths)

    @property
    def produces(self) -> bool:
        return self.induced in ('produce', 'both')

    @property
    def receives(self) -> bool:
        return self.induced in ('receive', 'both')


@dataclass(frozen=True)
class RobotDescription:
    """A validated robot file. `raw` is the checked config dict; `source` the file it came from."""
    name: str
    source: Path
    raw: dict = field(repr=False)
    surfaces: tuple = ()
    cranks: tuple = ()
    servos: tuple = ()
    passive_hinges: tuple = ()
    f_hover_hz: float = 0.0
    frequency_band_hz: tuple = (0.0, 0.0)
    timestep_s: float = 0.001

    @property
    def root(self) -> str:
        return self.raw['multibody']['root']

    @property
    def command_names(self) -> tuple:
        """The actuator-command names this robot listens to, each once (cranks, their offsets, servos)."""
        names = [c.command for c in self.cranks]
        names += [o.command for c in self.cranks for _k, o in c.offsets]
        names += [s.command for s in self.servos]
        return tuple(dict.fromkeys(names))

    @property
    def offset_commands(self) -> tuple:
        """The crank offset commands (stroke mean or amplitude; 0 at rest)."""
        return tuple(dict.fromkeys(o.command for c in self.cranks for _k, o in c.offsets))

    @property
    def total_mass_kg(self) -> float:
        return float(sum(b['mass'] for b in self.raw['multibody']['bodies']))

    def surface(self, name: str) -> Surface:
        for s in self.surfaces:
            if s.name == name:
                return s
        raise KeyError(f'robot {self.name!r} has no surface {name!r}; surfaces: {[s.name for s in self.surfaces]}')


def _crank_offset(raw, src: str, key: str) -> CrankOffset | None:
    if raw is None:
        return None
    o = validate(raw, _CRANK_OFFSET, src, key)
    if o['range'][0] > o['range'][1]:
        raise ConfigError(f"{src}: key '{key}.range': {o['range']} is inverted. Fix: write [low, high]")
    return CrankOffset(o['command'], o['sign'], tuple(o['range']))


def load_robot(name_or_path: str | os.PathLike | None = None) -> RobotDescription:
    """Read and check a robot description (see the module docstring). Raises ConfigError naming
    the file, the key and the fix."""
    path = robot_file(name_or_path)
    raw = load_config(path, ROBOT_SCHEMA, section='robot')
    src = str(path)
    mb = raw['multibody']
    if mb['source'] == 'spec':
        if not mb['bodies']:
            raise ConfigError(f'{src}: key robot.multibody.bodies: empty with source spec. Fix: list the bodies '
                              'or use source: mjcf with file:')
        bodies = []
        for i, b in enumerate(mb['bodies']):
            if b['joint'] is not None:
                b = dict(b, joint=validate(b['joint'], _JOINT, src, f'robot.multibody.bodies[{i}].joint'))
            bodies.append(b)
        mb['bodies'] = bodies
        names = [b['name'] for b in bodies]
        for i, b in enumerate(bodies):
            if b['parent'] != 'world' and b['parent'] not in names[:i]:
                raise ConfigError(f'{src}: key robot.multibody.bodies[{i}].parent: {b["parent"]!r} is not a body '
                                  f'listed before {b["name"]!r}. Fix: list parents first; known: {names[:i]}')
        if mb['root'] not in names:
            raise ConfigError(f'{src}: key robot.multibody.root: {mb["root"]!r} is not a body. Fix: one of {names}')
    elif not mb['file']:
        raise ConfigError(f'{src}: key robot.multibody.file: missing for source {mb["source"]}. '
                          'Fix: give the MJCF/URDF path (relative to config/ or absolute)')
    servos = tuple(Servo(s['name'], s['command'], s['kind'], s['joint'], tuple(s['range']), s['slew'], s['kp'],
                         s['kv'], s['initial']) for s in raw['drives']['servos'])
    servo_names = {s.name for s in servos}
    for i, s in enumerate(servos):
        if s.kind in ('position', 'torque') and not s.joint:
            raise ConfigError(f'{src}: key robot.drives.servos[{i}].joint: a {s.kind} servo needs a joint. '
                              'Fix: name the joint it drives')
        if s.range[0] > s.range[1]:
            raise ConfigError(f'{src}: key robot.drives.servos[{i}].range: low > high. Fix: write [low, high]')
    hinges = tuple(PassiveHinge(h['joint'], h['stiffness'], h['stop'], h['bias_servo'], h['bias_sign'], h['stop_timeconst'])
                   for h in raw['passive_hinges'])
    for i, h in enumerate(hinges):
        if h.bias_servo and h.bias_servo not in servo_names:
            raise ConfigError(f'{src}: key robot.passive_hinges[{i}].bias_servo: {h.bias_servo!r} is not a servo. '
                              f'Fix: one of {sorted(servo_names)} or empty for a fixed equilibrium')
    cranks = tuple(Crank(c['name'], c['command'], c['amplitude'], c['mean'], tuple(c['frequency_range']),
                         c['frequency_slew'], c['kp'], c['kv'],
                         tuple(CrankJoint(j['joint'], j['sign'], j['offset']) for j in c['joints']),
                         _crank_offset(c['mean_offset'], src, f'robot.drives.cranks[{i}].mean_offset'),
                         _crank_offset(c['amplitude_offset'], src, f'robot.drives.cranks[{i}].amplitude_offset'))
                   for i, c in enumerate(raw['drives']['cranks']))
    for i, c in enumerate(cranks):
        lo, hi = c.frequency_range_hz
        if lo > hi or hi <= 0.0:
            why = 'is inverted (low > high)' if lo > hi else 'holds no positive frequency'
            raise ConfigError(f"{src}: key 'robot.drives.cranks[{i}].frequency_range': [{lo:g}, {hi:g}] Hz {why}. "
                              f"Fix: write [low, high] with high > 0 Hz, e.g. [{min(lo, hi):g}, {max(lo, hi, 1.0):g}]")
    # One role per command name (cranks may share a frequency or an offset command, each with its sign).
    roles: dict = {}
    for c in cranks:
        for role, name in (('frequency', c.command), *((k, o.command) for k, o in c.offsets)):
            roles.setdefault(name, set()).add(role)
    servo_cmds = [s.command for s in servos]
    dup = {n for n in servo_cmds if servo_cmds.count(n) > 1 or n in roles}
    dup |= {n for n, r in roles.items() if len(r) > 1}
    if dup:
        raise ConfigError(f'{src}: key robot.drives: command names {sorted(dup)} used twice. Fix: one drive per command')
    surfaces = []
    for i, s in enumerate(raw['surfaces']):
        span, chord = np.asarray(s['span_axis'], float), np.asarray(s['chord_axis'], float)
        if abs(np.linalg.norm(span) - 1) > 1e-6 or abs(np.linalg.norm(chord) - 1) > 1e-6 or abs(span @ chord) > 1e-6:
            raise ConfigError(f'{src}: key robot.surfaces[{i}].span_axis/chord_axis: must be orthogonal unit '
                              'vectors. Fix: correct the axes')
        if s['induced'] in ('receive', 'both') and s['distance'] <= 0:
            raise ConfigError(f'{src}: key robot.surfaces[{i}].distance: a receiving surface needs the wake '
                              'distance (m) from the producing wings. Fix: add distance: <m>')
        if len(s['table']) not in (1, 2):
            raise ConfigError(f'{src}: key robot.surfaces[{i}].table: give [X.npy, Y.npy] or [strips.csv]')
        surfaces.append(Surface(s['name'], s['body'], tuple(s['table']), s['n_strips'], tuple(s['origin']),
                                tuple(span), tuple(chord), s['induced'], s['distance'], s['scale']))
    band = tuple(raw['flight']['frequency_band'])
    check_flight_block(src, raw['flight']['f_hover'], band)
    for i, c in enumerate(cranks):
        lo, hi = c.frequency_range_hz
        if not lo <= raw['flight']['f_hover'] <= hi:
            raise ConfigError(f"{src}: key 'robot.flight.f_hover': {raw['flight']['f_hover']:g} Hz is outside "
                              f"robot.drives.cranks[{i}].frequency_range [{lo:g}, {hi:g}] Hz (crank {c.name!r} "
                              f"cannot reach it). Fix: widen that frequency_range or correct f_hover")
    return RobotDescription(raw['name'], Path(path), raw, tuple(surfaces), cranks, servos, hinges,
                            raw['flight']['f_hover'], band, raw['physics']['timestep'])


# ---------------------------------------------------------------- MuJoCo model
def quat_from_axis_angle(axis_angle) -> np.ndarray:
    """[ax, ay, az, angle_rad] -> MuJoCo quaternion (w, x, y, z)."""
    a = np.asarray(axis_angle[:3], dtype=float)
    ang = float(axis_angle[3])
    n = np.linalg.norm(a)
    if n == 0.0 or ang == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    a = a / n
    return np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * a])


def _quat_to_mat(q) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def _mesh_path(name: str) -> Path:
    p = Path(name)
    for cand in (p, MESH_DIR / name, config_dir() / name):
        if cand.is_file():
            return cand.resolve()
    raise ConfigError(f'mesh {name!r} not found in {MESH_DIR} or {config_dir()}. Fix: give a path or copy the mesh there')


def build_spec(robot: RobotDescription, ground: bool = True, visual: bool = True) -> mujoco.MjSpec:
    """The robot as a mujoco.MjSpec: bodies (or the MJCF/URDF file), root free joint, passive hinge
    springs and stoppers, crank and servo actuators, the IMU site, a ground plane if `ground`.
    Joint axes in the config are in the parent frame and are converted to the child frame."""
    raw = robot.raw
    mb = raw['multibody']
    if mb['source'] == 'spec':
        spec = mujoco.MjSpec()
        spec.compiler.degree = False
        bodies = {'world': spec.worldbody}
        for b in mb['bodies']:
            parent = bodies[b['parent']]
            quat = quat_from_axis_angle(b['rotation'])
            body = parent.add_body(name=b['name'], pos=b['pos'], quat=quat)
            body.mass = b['mass']
            body.ipos = b['com']
            body.fullinertia = b['inertia']
            body.explicitinertial = True
            if b['name'] == mb['root']:
                body.add_freejoint(name=f'{b["name"]}_root')
            elif b['joint'] is not None:
                j = b['joint']
                axis_child = _quat_to_mat(quat).T @ np.asarray(j['axis'], dtype=float)
                body.add_joint(name=j['name'], type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis_child,
                               damping=[j['damping'], 0.0, 0.0], armature=j['armature'])
            if b['mesh'] and (visual or b['collision']):
                mesh_name = f'mesh_{b["name"]}'
                spec.add_mesh(name=mesh_name, file=str(_mesh_path(b['mesh'])))
                g = body.add_geom(name=f'geom_{b["name"]}', type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name,
                                  rgba=b['rgba'])
                g.mass = 0.0
                g.density = 0.0
                # robot geoms touch the ground only (contype 1 / conaffinity 0: no self-collision)
                g.contype = 1 if b['collision'] else 0
                g.conaffinity = 0
                g.group = 1
            bodies[b['name']] = body
    else:
        spec = mujoco.MjSpec.from_file(str(config_path(mb['file'])))
        spec.compiler.degree = False
        root = spec.body(mb['root'])
        if root is None:
            raise ConfigError(f'{robot.source}: key robot.multibody.root: body {mb["root"]!r} not in {mb["file"]}')
        if not any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in root.joints):
            root.add_freejoint(name=f'{mb["root"]}_root')
    phys = raw['physics']
    spec.option.timestep = phys['timestep'] / phys['substeps']
    spec.option.integrator = {'euler': mujoco.mjtIntegrator.mjINT_EULER,
                              'implicitfast': mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                              'implicit': mujoco.mjtIntegrator.mjINT_IMPLICIT,
                              'rk4': mujoco.mjtIntegrator.mjINT_RK4}[phys['integrator']]
    spec.option.gravity = phys['gravity']
    # Passive hinges: spring (stiffness about springref = the bias) and stoppers (range about the
    # bias; the simulator moves both with the servo each step).
    for h in robot.passive_hinges:
        j = spec.joint(h.joint)
        if j is None:
            raise ConfigError(f'{robot.source}: key robot.passive_hinges: joint {h.joint!r} not in the model')
        j.stiffness = [h.stiffness_n_m_rad, 0.0, 0.0]   # linear spring (higher polynomial terms 0)
        j.springref = 0.0
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.range = [-h.stop_rad, h.stop_rad]
        j.solref_limit = [h.stop_timeconst_s, 1.0]   # critically damped stopper
        j.solimp_limit = [0.95, 0.99, 0.001, 0.5, 2.0]   # hard: impedance 0.95..0.99 over 1 mrad
    for c in robot.cranks:
        for cj in c.joints:
            if spec.joint(cj.joint) is None:
                raise ConfigError(f'{robot.source}: key robot.drives.cranks.{c.name}: joint {cj.joint!r} not in the model')
            # PD servo: force = kp (ctrl - q) - kv q'; the simulator adds the velocity feed-forward
            # (kv/kp) target' to ctrl, so the force is kp (target - q) + kv (target' - q').
            spec.add_actuator(name=f'crank_{c.name}_{cj.joint}', target=cj.joint,
                              trntype=mujoco.mjtTrn.mjTRN_JOINT, gaintype=mujoco.mjtGain.mjGAIN_FIXED,
                              gainprm=[c.kp] + [0.0] * 9, biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                              biasprm=[0.0, -c.kp, -c.kv] + [0.0] * 7)
    for s in robot.servos:
        if s.kind == 'spring_bias':
            continue
        if spec.joint(s.joint) is None:
            raise ConfigError(f'{robot.source}: key robot.drives.servos.{s.name}: joint {s.joint!r} not in the model')
        if s.kind == 'position':
            spec.add_actuator(name=f'servo_{s.name}', target=s.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[s.kp] + [0.0] * 9,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0.0, -s.kp, -s.kv] + [0.0] * 7)
        else:
            spec.add_actuator(name=f'servo_{s.name}', target=s.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[1.0] + [0.0] * 9)
    imu_body = spec.body(raw['imu_site']['body'])
    if imu_body is None:
        raise ConfigError(f'{robot.source}: key robot.imu_site.body: {raw["imu_site"]["body"]!r} not in the model')
    imu_body.add_site(name='imu', pos=raw['imu_site']['pos'])
    for s in robot.surfaces:
        b = spec.body(s.body)
        if b is None:
            raise ConfigError(f'{robot.source}: key robot.surfaces.{s.name}.body: {s.body!r} not in the model')
        b.add_site(name=f'surface_{s.name}', pos=list(s.origin_m))
    if ground:
        spec.worldbody.add_geom(name='ground', type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                                rgba=[0.3, 0.35, 0.3, 1.0], contype=0, conaffinity=1)
    spec.worldbody.add_light(name='sun', pos=[0.0, 0.0, 5.0], dir=[0.0, 0.0, -1.0])
    return spec


def build_model(robot: RobotDescription, ground: bool = True, visual: bool = True) -> mujoco.MjModel:
    """Compile build_spec(robot, ground, visual)."""
    spec = build_spec(robot, ground=ground, visual=visual)
    try:
        return spec.compile()
    except ValueError as exc:
        raise ConfigError(f'{robot.source}: MuJoCo could not compile robot {robot.name!r}: {exc}. '
                          'Fix: check the bodies, joints and inertias named in the message') from None
