"""Sweep specification: what to vary, how often, and what to measure.

A spec is a YAML file with one top-level `sweep:` mapping, checked against `SPEC_SCHEMA` with
flap_msgs_py.config (a bad spec names the file, the key and the fix):

    sweep:
      name: gain_attitude_a
      seed: 7                        # sweep seed; every run's seed derives from it and its index
      base:
        scenario: attitude_a         # config/scenarios/attitude_a.yaml (name or path), or
                                     # inline: {name: .., task: a, ...} (the scenario itself)
        override:                    # dotted paths, applied to every run
          duration: 4.0
      design: grid                   # grid: Cartesian product of the `values` parameters; zip: aligned lists
      draws: 1                       # random draws per design point (distributions are drawn per run)
      parameters:                    # dotted path -> how it varies
        control.attitude_node.k_R: {values: [1.0, 2.0, 3.0]}
        control.attitude_node.k_Omega: {linspace: {start: 0.1, stop: 0.3, num: 3}}
        wind_speed_m_s: {distribution: uniform, low: 0.0, high: 1.0, to_scenario: false}
        wind_dir_rad: {distribution: uniform, low: 0.0, high: 6.283185307179586, to_scenario: false}
        robot_model.mass_scale: {distribution: normal, mean: 1.0, std: 0.05, low: 0.8, high: 1.2}
        attitude_controller: {distribution: choice, values: [tau1, tau3]}
      derived:                       # keys computed from parameters (safe arithmetic)
        wind.constant: "[wind_speed_m_s * cos(wind_dir_rad), wind_speed_m_s * sin(wind_dir_rad), 0.0]"
      metrics: [psi_max, psi_rms]    # numbers of analyze_bag (dotted: upsilon.torque_x); window_s is always kept
      objective: {metric: psi_rms, goal: min}

Dotted paths address the scenario (the `scenario:` section of its file, SCENARIO_SCHEMA of
flap_sim.scenario), with two namespaces of the sweep's own: `control.<node>.<param>` overrides
config/control.yaml for the run's ControlStack (as ControlStack.from_config(overrides=...)), and
`robot_model.mass_scale` / `robot_model.<key>` change the simulated robot only (the controllers keep
the nominal robot: a model error). `[i]` addresses a list item (wind.constant[0]). A parameter with
`to_scenario: false` is a variable only: a results column and a name in `derived` expressions,
where a path is written with '_' for '.', '[' and ']' (wind.speed -> wind_speed).

Runs are numbered 0..n_runs-1: index = design_point * draws + draw. Run i's random draws and its
simulation seed come from numpy's SeedSequence(seed, spawn_key=(i,)), so they depend on the sweep
seed and i alone: not on the executor, the order in which runs finish, or which runs were done
before (`flap sweep SPEC --only i` reproduces run i by itself).
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from flap_msgs_py.config import ConfigError, Field, config_path, read_yaml, validate
from flap_tools.sweep.paths import apply_overrides, eval_expression, set_path

DESIGNS = ('grid', 'zip')
# Dotted paths starting with these go to the run's controller and robot model, not to the scenario.
CONTROL_NS, ROBOT_NS = 'control', 'robot_model'
DISTRIBUTIONS = ('uniform', 'normal', 'loguniform', 'choice')
GOALS = ('min', 'max')
# Columns every results row has; parameter and metric names must not collide with them.
RESERVED_COLUMNS = ('index', 'seed', 'status', 'reason', 'wall_s', 'sim_time_s', 'end_reason', 'window_start_s',
                    'window_end_s', 'bag', 'window_s')

_PARAM_SCHEMA = {
    'values': Field(list, default=None, doc='discrete values (grid/zip axis, or the pool for choice)'),
    'linspace': {
        'start': Field(float), 'stop': Field(float), 'num': Field(int, range=(1, 100000)),
    },
    'distribution': Field(str, default=None, choices=DISTRIBUTIONS),
    'low': Field(float, default=None, doc='uniform/loguniform lower bound; clip bound for normal'),
    'high': Field(float, default=None, doc='uniform/loguniform upper bound; clip bound for normal'),
    'mean': Field(float, default=None),
    'std': Field(float, default=None, range=(0.0, None)),
    'p': Field(list, default=None, item=Field(float, range=(0.0, 1.0)), doc='choice probabilities'),
    'to_scenario': Field(bool, default=True, doc='false: only a variable of derived expressions (and a column)'),
}

SPEC_SCHEMA = {
    'name': Field(str, default=None, doc='sweep name (default: the spec file stem)'),
    'seed': Field(int, range=(0, 2**63 - 1), doc='sweep seed'),
    'base': {
        'scenario': Field(str, default=None, doc='scenario name in config/scenarios/ or a path to a scenario YAML'),
        'inline': Field(dict, default=None, doc='the scenario itself (a scenario file\'s scenario: section)'),
        'override': Field(dict, default=None, doc='dotted path -> value, applied to every run'),
    },
    'design': Field(str, default='grid', choices=DESIGNS),
    'draws': Field(int, default=1, range=(1, 10_000_000)),
    'parameters': Field(dict, doc='dotted path -> {values|linspace|distribution ...}'),
    'derived': Field(dict, default=None, item=Field(str),
                     doc='dotted scenario path -> expression of parameters, set after them'),
    'metrics': Field(list, item=Field(str)),
    'objective': {
        'metric': Field(str, default=None, doc='metric ranked for best/worst (default: first metric)'),
        'goal': Field(str, default='min', choices=GOALS),
    },
}


@dataclass(frozen=True)
class Parameter:
    """One swept scenario key.

    path: dotted path (e.g. start.position[2], control.attitude_node.k_R). kind: 'values' (a design axis) or
    'distribution' (drawn per run). values: the axis values or the choice pool. dist: distribution
    name; args: its numbers (low/high/mean/std, in the unit of the scenario key).
    """

    path: str
    kind: str
    values: tuple = ()
    dist: str | None = None
    args: Mapping[str, float] = field(default_factory=dict)
    p: tuple | None = None
    to_scenario: bool = True

    @property
    def var(self) -> str:
        """Its name in derived expressions: the path with '.', '[' and ']' as '_' (wind.speed -> wind_speed)."""
        return re.sub(r'_+$', '', re.sub(r'[.\[\]]', '_', self.path))

    @property
    def numeric(self) -> bool:
        """True when every value this parameter can take is a number (plots use a numeric axis)."""
        if self.kind == 'distribution' and self.dist != 'choice':
            return True
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.values)

    def draw(self, rng: np.random.Generator) -> Any:
        """One random value (distribution parameters only)."""
        a = self.args
        if self.dist == 'uniform':
            return float(rng.uniform(a['low'], a['high']))
        if self.dist == 'loguniform':
            return float(math.exp(rng.uniform(math.log(a['low']), math.log(a['high']))))
        if self.dist == 'normal':
            x = float(rng.normal(a['mean'], a['std']))
            lo, hi = a.get('low'), a.get('high')
            return float(min(max(x, lo if lo is not None else -math.inf), hi if hi is not None else math.inf))
        if self.dist == 'choice':
            k = int(rng.choice(len(self.values), p=self.p))
            return _plain(self.values[k])
        raise AssertionError(self.dist)


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, picklable.

    index, seed: the run's number and simulation seed. params: {parameter path: value}.
    scenario: the scenario mapping (the `scenario:` section of a scenario file). control:
    {node: {param: value}} overrides of config/control.yaml for this run's ControlStack.
    robot_model: overrides of the simulated robot's description (`mass_scale`, or dotted keys of its
    `robot:` section); the controllers keep the nominal robot, so this is a model error.
    """

    index: int
    seed: int
    params: Mapping[str, Any]
    scenario: Mapping[str, Any]
    metrics: tuple
    keep_bag_dir: str | None = None
    control: Mapping[str, Any] = field(default_factory=dict)
    robot_model: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec (see the module docstring)."""

    name: str
    seed: int
    scenario_name: str
    base_scenario: Mapping[str, Any]
    override: Mapping[str, Any]
    design: str
    draws: int
    parameters: tuple
    metrics: tuple
    objective_metric: str
    objective_goal: str
    source: str
    raw: Mapping[str, Any]
    derived: tuple = ()

    @property
    def axes(self) -> tuple:
        """Parameters with discrete values (design axes), in spec order."""
        return tuple(p for p in self.parameters if p.kind == 'values')

    @property
    def random(self) -> tuple:
        """Parameters drawn at random per run, in spec order."""
        return tuple(p for p in self.parameters if p.kind == 'distribution')

    @property
    def n_points(self) -> int:
        """Number of design points (grid product or zip length; 1 without axes)."""
        axes = self.axes
        if not axes:
            return 1
        if self.design == 'zip':
            return len(axes[0].values)
        return int(np.prod([len(p.values) for p in axes]))

    @property
    def n_runs(self) -> int:
        return self.n_points * self.draws

    @property
    def digest(self) -> str:
        """Hash of what determines the runs (spec content and base scenario); resume checks it."""
        blob = json.dumps({'spec': self.raw, 'scenario': self.base_scenario}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def point(self, point_index: int) -> dict:
        """Axis values of one design point."""
        axes = self.axes
        if not axes:
            return {}
        if self.design == 'zip':
            return {p.path: _plain(p.values[point_index]) for p in axes}
        # Row-major over axes in spec order (the last axis varies fastest), like itertools.product.
        sizes = [len(p.values) for p in axes]
        idx = np.unravel_index(point_index, sizes)
        return {p.path: _plain(p.values[int(k)]) for p, k in zip(axes, idx)}

    def run(self, index: int, keep_bag_dir: str | None = None) -> RunSpec:
        """The RunSpec of run `index`: a pure function of (spec, index)."""
        if not 0 <= index < self.n_runs:
            raise ConfigError(f'{self.source}: run index {index} is out of range: this sweep has runs '
                              f'0..{self.n_runs - 1}. Fix: pass an index in that range')
        params_ss, sim_ss = np.random.SeedSequence(self.seed, spawn_key=(index,)).spawn(2)
        rng = np.random.default_rng(params_ss)
        params = self.point(index // self.draws)
        for p in self.random:
            params[p.path] = p.draw(rng)
        seed = int(sim_ss.generate_state(1, dtype=np.uint32)[0])
        scenario = apply_overrides(self.base_scenario, self.override, self.source, 'sweep.base.override')
        to_set = {p.path: params[p.path] for p in self.parameters if p.to_scenario}
        scenario = apply_overrides(scenario, to_set, self.source, 'sweep.parameters')
        if self.derived:
            names = {p.var: params[p.path] for p in self.parameters}
            for path, expr in self.derived:
                set_path(scenario, path, eval_expression(expr, names, self.source, f'sweep.derived.{path}'),
                         self.source, 'sweep.derived')
        scenario['seed'] = seed
        control = scenario.pop(CONTROL_NS, None) or {}
        robot_model = scenario.pop(ROBOT_NS, None) or {}
        return RunSpec(index=index, seed=seed, params=params, scenario=scenario, metrics=self.metrics,
                       keep_bag_dir=keep_bag_dir, control=control, robot_model=robot_model)

    def runs(self, indices=None, keep_bag_dir: str | None = None) -> list:
        """RunSpecs for the given indices (default: all)."""
        idx = range(self.n_runs) if indices is None else indices
        return [self.run(int(i), keep_bag_dir) for i in idx]


def _plain(v: Any) -> Any:
    """numpy scalars -> Python scalars (picklable, YAML/Parquet friendly)."""
    return v.item() if isinstance(v, np.generic) else v


def _unknown_keys(data: Any, schema: Mapping, source: str, where: str) -> None:
    """Fail on a misspelt key before a 'missing key' error hides it, suggesting the closest known one."""
    import difflib

    if not isinstance(data, Mapping):
        return
    for k in data:
        if k not in schema:
            close = difflib.get_close_matches(str(k), list(schema), n=1)
            hint = f'did you mean {close[0]!r}?' if close else f'known keys: {sorted(schema)}'
            raise ConfigError(f'{source}: key {where + "." + str(k)!r}: unknown key ({hint}). '
                              f'Fix: remove it or correct its spelling')


def _parse_parameter(path: str, raw: Any, source: str, design: str) -> Parameter:
    where = f'sweep.parameters.{path}'
    if not isinstance(raw, Mapping):
        raise ConfigError(f'{source}: key {where!r}: expected a mapping such as {{values: [..]}} or '
                          f'{{distribution: uniform, low: .., high: ..}}, got {raw!r}. Fix: write one of those')
    _unknown_keys(raw, _PARAM_SCHEMA, source, where)
    cfg = validate(raw, _PARAM_SCHEMA | {'linspace': Field(dict, default=None)}, source, where)
    given = [k for k in ('values', 'linspace', 'distribution') if cfg[k] is not None]
    if cfg['distribution'] == 'choice':
        given.remove('values') if 'values' in given else None
    if len(given) != 1:
        raise ConfigError(f'{source}: key {where!r}: give exactly one of values, linspace or distribution '
                          f'(got {given or "none"}). Fix: keep one of them')
    if cfg['linspace'] is not None:
        ls = validate(cfg['linspace'], _PARAM_SCHEMA['linspace'], source, f'{where}.linspace')
        vals = tuple(float(v) for v in np.linspace(ls['start'], ls['stop'], ls['num']))
        return Parameter(path, 'values', vals, to_scenario=cfg['to_scenario'])
    if cfg['values'] is not None and cfg['distribution'] is None:
        vals = tuple(cfg['values'])
        _check_values(vals, source, f'{where}.values')
        if design == 'grid' and len(set(map(repr, vals))) != len(vals):
            raise ConfigError(f'{source}: key {where + ".values"!r}: repeated values {list(vals)}. '
                              f'Fix: list each value once (use draws: N for repetitions)')
        return Parameter(path, 'values', vals, to_scenario=cfg['to_scenario'])
    dist = cfg['distribution']
    need = {'uniform': ('low', 'high'), 'loguniform': ('low', 'high'), 'normal': ('mean', 'std'),
            'choice': ()}[dist]
    for k in need:
        if cfg[k] is None:
            raise ConfigError(f'{source}: key {where + "." + k!r}: missing for distribution {dist}. '
                              f'Fix: add {k}: <number>')
    args = {k: cfg[k] for k in ('low', 'high', 'mean', 'std') if cfg[k] is not None}
    if dist in ('uniform', 'loguniform') and not args['low'] < args['high']:
        raise ConfigError(f'{source}: key {where!r}: low ({args["low"]}) must be below high ({args["high"]}). '
                          f'Fix: swap or correct them')
    if dist == 'loguniform' and args['low'] <= 0:
        raise ConfigError(f'{source}: key {where + ".low"!r}: loguniform needs low > 0, got {args["low"]}. '
                          f'Fix: give a positive lower bound')
    if dist == 'choice':
        vals = tuple(cfg['values'] or ())
        if not vals:
            raise ConfigError(f'{source}: key {where + ".values"!r}: choice needs a non-empty values list. '
                              f'Fix: add values: [a, b, ...]')
        _check_values(vals, source, f'{where}.values')
        p = cfg['p']
        if p is not None:
            if len(p) != len(vals) or not math.isclose(sum(p), 1.0, abs_tol=1e-9):
                raise ConfigError(f'{source}: key {where + ".p"!r}: needs {len(vals)} probabilities summing to 1, '
                                  f'got {p}. Fix: give one probability per value, summing to 1')
            p = tuple(p)
        return Parameter(path, 'distribution', vals, 'choice', {}, p, cfg['to_scenario'])
    return Parameter(path, 'distribution', (), dist, args, None, cfg['to_scenario'])


def _check_values(vals: tuple, source: str, where: str) -> None:
    if not vals:
        raise ConfigError(f'{source}: key {where!r}: empty list. Fix: give at least one value')
    nums = [isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals]
    strs = [isinstance(v, str) for v in vals]
    bools = [isinstance(v, bool) for v in vals]
    if not (all(nums) or all(strs) or all(bools)):
        raise ConfigError(f'{source}: key {where!r}: values mix types ({list(vals)}); a results column '
                          f'has one type. Fix: use all numbers, all strings or all true/false')
    if all(nums) and not all(math.isfinite(v) for v in vals):
        raise ConfigError(f'{source}: key {where!r}: non-finite value in {list(vals)}. Fix: use finite numbers')


def load_spec(path: str | os.PathLike, overrides: Mapping[str, Any] | None = None) -> SweepSpec:
    """Read and check a sweep spec; raises ConfigError naming the key and the fix.

    overrides: extra {dotted path: value} for every run, after the spec's own base.override
    (`flap sweep --set duration=4`); they are part of the spec's digest.
    """
    p = Path(path)
    data = read_yaml(p)
    source = str(p)
    if not isinstance(data, Mapping) or 'sweep' not in data:
        raise ConfigError(f'{source}: key \'sweep\': missing required section. Fix: put the spec under a '
                          f'top-level sweep: mapping')
    raw = copy.deepcopy(data['sweep'])
    if overrides:
        if not isinstance(raw, dict) or not isinstance(raw.get('base'), dict):
            raise ConfigError(f'{source}: key \'sweep.base\': missing required section. Fix: add a base: mapping')
        raw['base']['override'] = dict(raw['base'].get('override') or {}, **overrides)
    return spec_from_dict(raw, source, default_name=p.stem)


def spec_from_dict(raw: Mapping, source: str = '<spec>', default_name: str = 'sweep',
                   base_scenario: Mapping | None = None, check: bool | None = None) -> SweepSpec:
    """Check a `sweep:` mapping (see load_spec).

    base_scenario: use this mapping instead of reading the file. check: validate run 0's scenario and
    control overrides with flap_sim / flap_control (default: only when the scenario comes from a file).
    """
    if check is None:
        check = base_scenario is None
    _unknown_keys(raw, SPEC_SCHEMA, source, 'sweep')
    if isinstance(raw, Mapping):
        _unknown_keys(raw.get('base'), SPEC_SCHEMA['base'], source, 'sweep.base')
    cfg = validate(raw, SPEC_SCHEMA | {'objective': Field(dict, default=None)}, source, 'sweep')
    obj = validate(cfg['objective'] or {}, SPEC_SCHEMA['objective'], source, 'sweep.objective')
    base = cfg['base']
    design = cfg['design']
    params_raw = cfg['parameters']
    if not params_raw:
        raise ConfigError(f'{source}: key \'sweep.parameters\': empty. Fix: name at least one scenario key '
                          f'to vary, e.g. wind.speed_m_s: {{values: [0.0, 0.5]}}')
    params = tuple(_parse_parameter(str(k), v, source, design) for k, v in params_raw.items())
    metrics = tuple(cfg['metrics'])
    if not metrics:
        raise ConfigError(f'{source}: key \'sweep.metrics\': empty. Fix: list metrics such as [psi_max, psi_rms]')
    for name in [p.path for p in params] + list(metrics):
        if name in RESERVED_COLUMNS:
            raise ConfigError(f'{source}: key {name!r}: collides with the results column of that name. '
                              f'Fix: the reserved names are {list(RESERVED_COLUMNS)}')
    derived = tuple((str(k), v) for k, v in (cfg['derived'] or {}).items())
    for k, _ in derived:
        if any(p.path == k and p.to_scenario for p in params):
            raise ConfigError(f'{source}: key {"sweep.derived." + k!r}: also a swept parameter. Fix: set it '
                              f'in one place (mark the parameter to_scenario: false to use it as a variable)')
    vars_ = [p.var for p in params]
    if len(set(vars_)) != len(vars_):
        raise ConfigError(f'{source}: key \'sweep.parameters\': two parameters share the expression name '
                          f'in {vars_}. Fix: rename one')
    dup = set(p.path for p in params) & set(metrics)
    if dup:
        raise ConfigError(f'{source}: key {sorted(dup)[0]!r}: both a parameter and a metric. Fix: rename one')
    axes = [p for p in params if p.kind == 'values']
    if design == 'zip' and axes:
        lens = {p.path: len(p.values) for p in axes}
        if len(set(lens.values())) != 1:
            raise ConfigError(f'{source}: key \'sweep.design\': zip needs value lists of one length, got '
                              f'{lens}. Fix: make them equal or use design: grid')
    metric = obj['metric'] or metrics[0]
    if metric not in metrics:
        raise ConfigError(f'{source}: key \'sweep.objective.metric\': {metric!r} is not among the metrics '
                          f'{list(metrics)}. Fix: add it to metrics or pick one of them')
    scenario_name = base['scenario']
    if (scenario_name is None) == (base['inline'] is None) and base_scenario is None:
        raise ConfigError(f'{source}: key \'sweep.base\': give exactly one of scenario (a name or path) or '
                          f'inline (the scenario mapping). Fix: keep one of them')
    if base['inline'] is not None and base_scenario is None:
        base_scenario = base['inline']
        scenario_name = f'inline:{base_scenario.get("name", "?")}'
    if base_scenario is None:
        try:
            f = config_path(scenario_name, 'scenarios')
        except ConfigError as exc:
            raise ConfigError(f'{source}: key \'sweep.base.scenario\': scenario {exc}') from None
        base_scenario = read_yaml(f) or {}
        if isinstance(base_scenario, Mapping) and 'scenario' in base_scenario:
            base_scenario = base_scenario['scenario']  # scenario files keep it under scenario:
    if not isinstance(base_scenario, Mapping):
        raise ConfigError(f'{source}: key \'sweep.base.scenario\': {scenario_name!r} is not a mapping. '
                          f'Fix: point at a scenario YAML')
    if check:
        base_scenario = normalised_scenario(base_scenario, f'{source} (base scenario {scenario_name})')
    spec = SweepSpec(name=cfg['name'] or default_name, seed=cfg['seed'], scenario_name=scenario_name,
                     base_scenario=copy.deepcopy(dict(base_scenario)), override=dict(base['override'] or {}),
                     design=design, draws=cfg['draws'], parameters=params, metrics=metrics,
                     objective_metric=metric, objective_goal=obj['goal'], source=source,
                     raw=copy.deepcopy(dict(raw)), derived=derived)
    first = spec.run(0)  # walks every dotted path once: a bad path fails here, not mid-sweep
    if check:
        check_control_paths(spec)
        check_run(first, source)
    return spec


def normalised_scenario(scenario: Mapping, source: str) -> dict:
    """The scenario with the simulator's defaults filled in (so paths reach default lists), if installed."""
    try:
        from flap_sim.scenario import scenario_from_dict
    except ImportError:
        return dict(scenario)
    return copy.deepcopy(scenario_from_dict(copy.deepcopy(dict(scenario)), source=source).raw)


def check_control_paths(spec: SweepSpec) -> None:
    """Every `control.<node>.<param>` path of the spec names a control node and one of its parameters
    (config/control.yaml); a misspelt one would otherwise be an override nobody reads."""
    import difflib

    from flap_tools.sweep.paths import split_path
    try:
        from flap_control.params import load_all
    except ImportError:
        return
    known = load_all()
    paths = ([('sweep.parameters', p.path) for p in spec.parameters if p.to_scenario]
             + [('sweep.base.override', str(k)) for k in spec.override] + [('sweep.derived', k) for k, _ in spec.derived])
    for where, path in paths:
        keys = split_path(path, spec.source, where)
        if keys[0] != CONTROL_NS:
            continue
        key = f'{where}.{path}'
        if len(keys) < 3 or not all(isinstance(k, str) for k in keys[1:3]):
            raise ConfigError(f'{spec.source}: key {key!r}: a control path is control.<node>.<param>. '
                              f'Fix: e.g. control.attitude_node.k_R (nodes: {sorted(known)})')
        for name, pool, what in ((keys[1], known, 'control node'), (keys[2], known.get(keys[1], {}), f'parameter of {keys[1]}')):
            if name not in pool:
                close = difflib.get_close_matches(name, list(pool), n=1)
                hint = f'did you mean {close[0]!r}? ' if close else ''
                raise ConfigError(f'{spec.source}: key {key!r}: {name!r} is not a {what} (config/control.yaml). '
                                  f'Fix: {hint}use one of {sorted(pool)}')


def check_run(run: RunSpec, source: str) -> None:
    """Check a run's scenario and controller overrides with their owners' schemas, where installed.

    A misspelt scenario key or control gain then fails when the spec is loaded, naming the key.
    """
    try:
        from flap_sim.scenario import scenario_from_dict
    except ImportError:
        scenario_from_dict = None
    if scenario_from_dict is not None:
        try:
            scenario_from_dict(copy.deepcopy(dict(run.scenario)), source=f'{source} (scenario of run 0)')
        except ConfigError as exc:
            raise ConfigError(f'{exc} [the swept path or base.override that sets it is in {source}]') from None
    if run.control:
        try:
            from flap_control.params import load_all
        except ImportError:
            return
        try:
            load_all(None, copy.deepcopy(dict(run.control)))
        except ConfigError as exc:
            raise ConfigError(f'{exc} [set through control.* paths in {source}]') from None

