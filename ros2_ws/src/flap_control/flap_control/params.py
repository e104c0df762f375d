"""Schemas of config/control.yaml (one per node, `node: {ros__parameters: ...}`) and the typed
parameter objects built from them (FilterParams ... AttitudeParams, see build_params). The nodes and
the embedded ControlStack both go through these functions, so the two compute with the same numbers.
Names follow docs/model.md section 4.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Mapping, Sequence

from flap_msgs_py.config import ConfigError, Field, config_path, load_config, validate
from flap_msgs_py.errors import did_you_mean

from .attitude import AttitudeGains

VEC3 = Field(list, length=3, item=Field(float))
POS = (0.0, None)

FILTER = {
    'w_n': Field(float, unit='rad/s', range=(1e-3, None), doc='natural frequency (2 pi 8)'),
    'zeta': Field(float, range=(1e-3, 10.0), doc='damping ratio'),
    'max_gap_s': Field(float, unit='s', range=POS, default=0.1),
    'publish_period_s': Field(float, unit='s', range=POS, default=0.0),
    'input_timeout_s': Field(float, unit='s', range=POS, default=0.1),
    'notch_hz': Field(float, unit='Hz', range=POS, default=0.0,
                      doc='frequency of a notch after the low-pass (0: none, the paper)'),
    'notch_q': Field(float, range=(1e-2, 100.0), default=2.0, doc='quality factor of each notch'),
}
ESO = {
    'G_p': VEC3, 'G_v': VEC3, 'G_z': VEC3,
    'rho_e': Field(float, range=(1e-3, 1.0)),
    'max_gap_s': Field(float, unit='s', range=POS, default=0.2),
    'max_dt_s': Field(float, unit='s', range=(1e-6, None), default=0.02),
    'step_s': Field(float, unit='s', range=(1e-6, 1.0), default=0.001),
    'publish_period_s': Field(float, unit='s', range=POS, default=0.0),
    'input_timeout_s': Field(float, unit='s', range=POS, default=0.1),
}
REFERENCE = {
    'task': Field(str),
    'control_period_s': Field(float, unit='s', range=(1e-4, 1.0)),
    'start_delay_s': Field(float, unit='s', range=POS, default=0.0),
    'input_timeout_s': Field(float, unit='s', range=POS, default=0.1),
    'wait_for_due_pose': Field(bool, default=True, doc='hold a tick until the pose due by then arrives'),
    'pose_period_samples': Field(int, range=(1, 1000), default=8,
                                 doc='pose intervals and latencies the period/latency medians use'),
    'pose_overdue_periods': Field(float, range=(0.0, 100.0), default=1.0,
                                  doc='a pose this many pose periods past its due time is not waited for'),
    'pose_wait_wall_s': Field(float, unit='s', range=(1e-3, 10.0), default=0.05,
                              doc='reference_node: longest wall time a held tick waits for its pose'),
}
TRAJECTORY = {
    'controller': Field(str, choices=('u_t1', 'u_t2', 'u_t3')),
    'control_period_s': Field(float, unit='s', range=(1e-4, 1.0)),
    'input_timeout_s': Field(float, unit='s', range=POS),
    'u_t1': {'K_s': VEC3, 'K_p': VEC3, 'K_v': VEC3, 'K_ep': VEC3, 'K_ev': VEC3, 'K_eI': VEC3, 'K_Ip': VEC3,
             'K_Iv': VEC3, 'c_s': Field(float), 'rho_s': Field(float, range=(0.0, 1.0)),
             'e_Ib': Field(float, range=POS)},
    'u_t2': {'K_ep2': VEC3, 'K_p2': VEC3, 'K_ev2': VEC3, 'feedforward': Field(bool, default=True)},
    'u_t3': {'K_s3': VEC3, 'K_v3': VEC3, 'K_ep3': VEC3, 'K_ev3': VEC3},
    'desired_attitude': {'eps_k': Field(float, range=POS), 'u_min_m_s2': Field(float, unit='m/s^2', range=POS),
                         'v_min_m_s': Field(float, unit='m/s', range=POS)},
    'tracker': {'K_wf': Field(float, range=POS), 'k_Rf': Field(float, range=POS), 'G_f': VEC3,
                'dt_s': Field(float, unit='s', range=(1e-6, 0.1))},
    'g_m_s2': Field(float, unit='m/s^2', range=(0.0, 100.0)),
    'frequency_max_hz': Field(float, unit='Hz', range=POS, default=0.0,
                              doc="controller's upper flapping-frequency limit; 0 = the robot's band top"),
}
# Named gain sets (config/control.yaml): `gain_set: NAME` selects one; `gain_sets: {NAME: {key: value}}`
# holds each set as changes on top of the node's base values, which are the paper's (docs/model.md 4), so
# the set 'paper' is the base itself and needs no entry.
GAIN_SET_KEYS = {'gain_set': Field(str, default='paper', doc="'paper' (the base values) or a key of gain_sets"),
                 'gain_sets': Field(dict, default={}, doc='named changes on top of the base values')}
TRAJECTORY.update(GAIN_SET_KEYS)
FILTER.update(GAIN_SET_KEYS)
# Changes of the robot's allocation (robot config `allocation:`, flap_control.allocation) by robot name:
# {ROBOT: {CHANNEL: {gain, limit}}}; checked against the robot's channels when the allocation is built.
ALLOCATION = Field(dict, default={}, doc="{robot name: {channel: {gain, limit}}} on top of the robot config's allocation")
ATTITUDE = {
    'controller': Field(str, choices=('tau1', 'tau2', 'tau3')),
    'control_period_s': Field(float, unit='s', range=(1e-4, 1.0)),
    'input_timeout_s': Field(float, unit='s', range=POS),
    'use_rate_filter': Field(bool, default=True),
    'G': VEC3, 'c': Field(float, range=POS),
    'k_R': Field(float, range=POS), 'k_Omega': Field(float, range=POS),
    'delta_b': Field(float, range=POS), 'eps': Field(float, range=(1e-12, None)),
    'k_J': Field(float, range=POS), 'sigma': Field(float, range=POS),
    'J0': Field(float, unit='kg m^2', range=POS),
    'J_min': Field(float, unit='kg m^2', range=(1e-12, None),
                   doc="tau2: smallest eigenvalue of Jbar (projection keeps it positive definite)"),
    'J_max': Field(float, unit='kg m^2', range=(1e-12, None), doc="tau2: largest eigenvalue of Jbar (projection)"),
    'k_v': Field(float, range=POS), 'rho_v': Field(float, range=(0.0, 1.0)),
    'phi_v': Field(float, unit='rad/s', range=POS, default=0.0,
                   doc="tau3: boundary layer of sgn(e_A)|e_A|^rho_v (0: the paper's term)"),
    'error_form': Field(str, choices=('paper', 'half_angle', 'monotonic'), default='paper',
                        doc="attitude error: 'paper' e_R, or 'half_angle' 2 e_R / sqrt(1 + tr(R_d^T R))"),
    'k_ff': Field(list, length=3, item=Field(float), default=[0.0, 0.0, 0.0],
                  doc='N m per rad/s, desired body-rate feed-forward (0: the paper)'),
    'k_ffa': Field(list, length=3, item=Field(float), default=[0.0, 0.0, 0.0],
                   doc='N m per rad/s^2, desired body-acceleration feed-forward (0: the paper)'),
    'ff_cutoff_hz': Field(list, length=3, item=Field(float, unit='Hz', range=POS), default=[0.0, 0.0, 0.0],
                          doc='per-axis first-order low-pass of the feed-forward torque (0: none)'),
    'lag_zero_hz': Field(list, length=3, item=Field(float, unit='Hz', range=POS), default=[0.0, 0.0, 0.0],
                         doc='per-axis lag compensator zero on the feedback torque (0: none)'),
    'lag_pole_hz': Field(list, length=3, item=Field(float, unit='Hz', range=POS), default=[0.0, 0.0, 0.0],
                         doc='per-axis lag compensator pole (below the zero)'),
    'allocation': ALLOCATION,
    'plugin': Field(str, default='', doc="dotted name 'package.module:factory' of a user attitude controller "
                    "(flap_control.plugin.Controller) replacing `controller`; '' = the built-in law"),
    'plugin_params': Field(dict, default={}, doc='keyword arguments of the plugin factory (its gains, SI units)'),
}
ATTITUDE.update(GAIN_SET_KEYS)
SCHEMAS = {'filter_node': FILTER, 'eso_node': ESO, 'reference_node': REFERENCE,
           'trajectory_node': TRAJECTORY, 'attitude_node': ATTITUDE}


def load_node_params(node: str, path=None, overrides: dict | None = None) -> dict:
    """Validated ros__parameters of `node` from config/control.yaml, with its selected gain set applied
    to the file's values and then the optional nested overrides on top (an override always wins, also
    over a key the gain set changes; overriding `gain_set` itself selects another set)."""
    p = config_path(path or 'control.yaml')
    data = load_config(p, {node: {'ros__parameters': SCHEMAS[node]}}, allow_extra=True)[node]['ros__parameters']
    if not overrides:
        return resolve_gain_set(node, data, str(p))
    select = {k: overrides[k] for k in GAIN_SET_KEYS if k in overrides}
    if select:
        data = validate(_deep_merge(data, select), SCHEMAS[node], f'{p} (+ overrides)', node)
    data = resolve_gain_set(node, data, str(p))
    return validate(_deep_merge(data, overrides), SCHEMAS[node], f'{p} (+ overrides)', node)


def resolve_gain_set(node: str, params: dict, source: str = '<parameters>') -> dict:
    """The node's parameters with its selected gain set applied (`gain_set` names it; 'paper' = the base
    values): the set's keys replace the base values. Apply it to the file's values only (as
    load_node_params does); applied to parameters a user has changed, it would undo their changes to
    the set's keys."""
    if 'gain_set' not in SCHEMAS[node]:
        return params
    name = params['gain_set']
    if name == 'paper':
        return params
    sets = params.get('gain_sets') or {}
    if name not in sets:
        raise ConfigError(f"{source}: key '{node}.gain_set': unknown gain set {name!r}{did_you_mean(name, ['paper', *sets])}. Fix: use 'paper' or one of "
                          f"{sorted(sets)} (defined under {node}.gain_sets)")
    return validate(_deep_merge(params, sets[name]), SCHEMAS[node], f'{source} (gain set {name})', node)


def gain_set_overrides(name: str, path=None) -> dict:
    """{node: {'gain_set': name}} for every node of config/control.yaml that defines the gain set `name`
    ('paper', the base values: every node with gain sets). A set no node defines is a ConfigError."""
    out, known = {}, {'paper'}
    for node, schema in SCHEMAS.items():
        if 'gain_set' not in schema:
            continue
        p = config_path(path or 'control.yaml')
        sets = load_config(p, {node: {'ros__parameters': schema}}, allow_extra=True)[node]['ros__parameters']['gain_sets']
        known |= set(sets)
        if name == 'paper' or name in sets:
            out[node] = {'gain_set': name}
    if not out:
        raise ConfigError(f'gain set {name!r}: no node of {config_path(path or "control.yaml")} defines it'
                          f'{did_you_mean(name, known)}. Fix: use one of {sorted(known)}')
    return out


def load_all(path=None, overrides: dict | None = None) -> dict:
    """{node: params} for every control node; overrides is {node: {key: value}}."""
    overrides = overrides or {}
    return {n: load_node_params(n, path, overrides.get(n)) for n in SCHEMAS}


def validate_node_params(node: str, params: dict, source: str = '<ros parameters>', path=None) -> dict:
    """Validate a node's nested parameters rebuilt from its ROS parameters. The node declared them with
    load_node_params' values (gain set applied) as defaults, so every value is taken as given; only
    when the user selected another `gain_set` are that set's values applied to the file's base, with
    the user's other changes kept on top."""
    params = validate(params, SCHEMAS[node], source, node)
    if 'gain_set' not in SCHEMAS[node]:
        return params
    default = load_node_params(node, path)
    if params['gain_set'] == default['gain_set']:
        return params
    base_flat = flatten(default)
    changed = {k: v for k, v in flatten(params).items() if base_flat.get(k) != v}
    chosen = load_node_params(node, path, {'gain_set': params['gain_set'], 'gain_sets': params['gain_sets']})
    return validate(_deep_merge(chosen, unflatten(changed)), SCHEMAS[node], source, node)


def _deep_merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def flatten(params: dict, prefix: str = '') -> dict[str, Any]:
    """Nested dict -> {'a.b': value} (ROS parameter names)."""
    out = {}
    for k, v in params.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def unflatten(flat: dict[str, Any]) -> dict:
    """{'a.b': value} -> nested dict."""
    out: dict = {}
    for name, v in flat.items():
        parts = name.split('.')
        d = out
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = v
    return out


def attitude_gains(p: dict) -> AttitudeGains:
    """AttitudeGains from attitude_node parameters."""
    if not p['J_min'] <= p['J0'] <= p['J_max']:
        from flap_msgs_py.config import ConfigError
        raise ConfigError(f"attitude_node: J0 {p['J0']} kg m^2 is outside [J_min, J_max] = [{p['J_min']}, {p['J_max']}]. "
                          "Fix: choose J_min <= J0 <= J_max (tau2's Jbar starts at J0 I inside its projection bounds)")
    return AttitudeGains(G=tuple(p['G']), c=p['c'], k_R=p['k_R'], k_Omega=p['k_Omega'], delta_b=p['delta_b'],
                         eps=p['eps'], k_J=p['k_J'], sigma=p['sigma'], J0=p['J0'], J_min=p['J_min'], J_max=p['J_max'],
                         k_v=p['k_v'], rho_v=p['rho_v'], phi_v=p['phi_v'], error_form=p['error_form'],
                         k_ff=tuple(p['k_ff']), k_ffa=tuple(p['k_ffa']), ff_cutoff_hz=tuple(p['ff_cutoff_hz']),
                         lag_zero_hz=tuple(p['lag_zero_hz']), lag_pole_hz=tuple(p['lag_pole_hz']))


# ---------------------------------------------------------------- typed parameters
@dataclass(frozen=True)
class FilterParams:
    """filter_node (docs/model.md 4.1)."""
    w_n: float                 # rad/s
    zeta: float
    max_gap_s: float
    publish_period_s: float    # 0: every sample
    input_timeout_s: float
    notch_hz: float = 0.0      # Hz, 0: no notch
    notch_q: float = 2.0


@dataclass(frozen=True)
class EsoParams:
    """eso_node (docs/model.md 4.4): diagonal gains G_p, G_v, G_z (3,), exponent rho_e."""
    G_p: Sequence[float]
    G_v: Sequence[float]
    G_z: Sequence[float]
    rho_e: float
    max_gap_s: float
    max_dt_s: float
    step_s: float
    publish_period_s: float
    input_timeout_s: float


@dataclass(frozen=True)
class ReferenceParams:
    """reference_node: the task by name, the control tick and how a tick waits for its due pose."""
    task: str
    control_period_s: float
    start_delay_s: float
    input_timeout_s: float
    wait_for_due_pose: bool
    pose_period_samples: int
    pose_overdue_periods: float
    pose_wait_wall_s: float


@dataclass(frozen=True)
class DesiredAttitudeParams:
    eps_k: float
    u_min_m_s2: float
    v_min_m_s: float


@dataclass(frozen=True)
class TrackerParams:
    K_wf: float                # 1/s
    k_Rf: float                # 1/s^2
    G_f: Sequence[float]
    dt_s: float


@dataclass(frozen=True)
class TrajectoryParams:
    """trajectory_node (docs/model.md 4.5-4.6); gains: the chosen controller's section (u_t1/u_t2/u_t3)."""
    controller: str
    control_period_s: float
    input_timeout_s: float
    gains: Mapping[str, Any]
    desired_attitude: DesiredAttitudeParams
    tracker: TrackerParams
    frequency_max_hz: float    # 0: the robot's band top


@dataclass(frozen=True)
class AttitudeParams:
    """attitude_node (docs/model.md 4.3, 4.7); plugin: dotted name of a user Controller ('' = `controller`)."""
    controller: str
    control_period_s: float
    input_timeout_s: float
    use_rate_filter: bool
    gains: AttitudeGains
    allocation: Mapping[str, Any]   # {robot name: {channel: {gain, limit}}} (flap_control.allocation)
    plugin: str = ''
    plugin_params: Mapping[str, Any] = field(default_factory=dict)


def _flat(cls, p: dict):
    return cls(**{f.name: p[f.name] for f in fields(cls)})


def filter_params(p: dict) -> FilterParams:
    return _flat(FilterParams, p)


def eso_params(p: dict) -> EsoParams:
    return _flat(EsoParams, p)


def reference_params(p: dict) -> ReferenceParams:
    return _flat(ReferenceParams, p)


def trajectory_params(p: dict) -> TrajectoryParams:
    return TrajectoryParams(p['controller'], p['control_period_s'], p['input_timeout_s'], p[p['controller']],
                            _flat(DesiredAttitudeParams, p['desired_attitude']), _flat(TrackerParams, p['tracker']),
                            p['frequency_max_hz'])


def attitude_params(p: dict) -> AttitudeParams:
    return AttitudeParams(p['controller'], p['control_period_s'], p['input_timeout_s'], p['use_rate_filter'],
                          attitude_gains(p), dict(p['allocation']), p.get('plugin') or '', dict(p.get('plugin_params') or {}))


BUILDERS = {'filter_node': filter_params, 'eso_node': eso_params, 'reference_node': reference_params,
            'trajectory_node': trajectory_params, 'attitude_node': attitude_params}


def build_params(node: str, p: dict):
    """The typed parameters of `node` from its validated parameter dict (load_node_params)."""
    return BUILDERS[node](p)
