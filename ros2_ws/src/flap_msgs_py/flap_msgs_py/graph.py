"""Graph files: a YAML list of ROS 2 nodes (package, executable, parameters, remaps, env) parsed and
checked into a Graph, with `$(arg name)` graph arguments and the recorder node added on request.
The file format is described in flap_msgs_py.launcher, which runs a Graph."""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .config import ConfigError, Field, config_path, read_yaml, validate

RECORDER_PACKAGE = 'flap_msgs_py'
RECORDER_EXECUTABLE = 'recorder_node'
RECORDER_NAME = 'recorder'

GRAPH_SCHEMA = {
    'name': Field(str, default=''),
    'use_sim_time': Field(bool, default=False),
    'env': Field(dict, default={}),
    'args': Field(dict, default={}),
}

NODE_SCHEMA = {
    'name': Field(str, default=''),
    'package': Field(str),
    'executable': Field(str),
    'parameters': Field(list, default=[]),
    'remaps': Field(dict, default={}),
    'use_sim_time': Field(bool, default=None),
    'env': Field(dict, default={}),
    'args': Field(list, default=[]),
    'end_of_run': Field(bool, default=False),
    'stop_last': Field(bool, default=False),
    'required': Field(bool, default=None),      # None: true for the recorder, false for any other node
    'when': Field(dict, default={}),             # started only when every named graph argument has this value
}

_ARG_RE = re.compile(r'\$\(arg ([A-Za-z_][A-Za-z0-9_]*)\)')
_NAME_RE = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')


class GraphError(ConfigError):
    """A graph file is malformed: names the file, the key and the fix."""


@dataclass
class NodeSpec:
    """One node of a graph."""

    name: str
    package: str
    executable: str
    parameters: list = field(default_factory=list)   # dicts (inline) and Paths (parameter files)
    remaps: dict = field(default_factory=dict)
    use_sim_time: bool = False
    env: dict = field(default_factory=dict)
    args: list = field(default_factory=list)
    end_of_run: bool = False
    stop_last: bool = False
    required: bool = False


def is_recorder(package: str, executable: str) -> bool:
    """The recorder node (flap_msgs_py recorder_node), whatever its name in the graph."""
    return package == RECORDER_PACKAGE and executable == RECORDER_EXECUTABLE


@dataclass
class Graph:
    """A parsed graph file."""

    name: str
    path: Path
    nodes: list
    args: dict
    use_sim_time: bool = False
    env: dict = field(default_factory=dict)

    def node(self, name: str) -> NodeSpec:
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(name)


# ------------------------------------------------------------------ graph files

def _validate(data: Any, schema: dict, source: str, key: str) -> dict:
    try:
        return validate(data, schema, source, key)
    except GraphError:
        raise
    except ConfigError as exc:
        raise GraphError(str(exc)) from None


def _substitute(value: Any, args: dict, source: str, key: str) -> Any:
    if isinstance(value, dict):
        return {k: _substitute(v, args, source, f'{key}.{k}' if key else str(k)) for k, v in value.items()}
    if isinstance(value, list):
        return [_substitute(v, args, source, f'{key}[{i}]') for i, v in enumerate(value)]
    if isinstance(value, str) and '$(arg' in value:
        for name in _ARG_RE.findall(value):
            if name not in args:
                raise GraphError(f'{source}: key {key!r}: unknown graph argument {name!r}. '
                                 f'Fix: declare it under graph.args (known: {sorted(args) or "none"})')
        whole = _ARG_RE.fullmatch(value.strip())
        if whole:
            return args[whole.group(1)]
        return _ARG_RE.sub(lambda m: str(args[m.group(1)]), value)
    return value


def _like(default: Any, value: Any, source: str, name: str) -> Any:
    """A command-line value in the type of the argument's default (ROS parameters are typed: 50 != 50.0)."""
    if isinstance(default, bool) or default is None:
        if default is not None and not isinstance(value, bool):
            raise GraphError(f'{source}: graph argument {name!r}: expected true or false, got {value!r}')
        return value
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(default, str) and not isinstance(value, str):
        return str(value)
    if isinstance(default, (int, float)) and not isinstance(value, (int, float)):
        raise GraphError(f'{source}: graph argument {name!r}: expected a number like {default!r}, got {value!r}')
    return value


def _when_holds(when: dict, args: dict, source: str, key: str) -> bool:
    """A node's `when: {arg: value}`: every named graph argument has that value."""
    for name, value in when.items():
        if name not in args:
            raise GraphError(f'{source}: key {key + ".when"!r}: unknown graph argument {name!r}. '
                             f'Fix: declare it under graph.args (known: {sorted(args) or "none"})')
        if str(args[name]) != str(value):
            return False
    return True


def parse_arg_overrides(items: list[str]) -> dict:
    """['name:=value', ...] -> {name: YAML-typed value}."""
    out = {}
    for item in items:
        if ':=' not in item:
            raise GraphError(f'graph argument {item!r}: expected name:=value')
        name, text = item.split(':=', 1)
        try:
            out[name.strip()] = yaml.safe_load(text) if text != '' else ''
        except yaml.YAMLError:
            out[name.strip()] = text
    return out


def resolve_graph_path(graph: str | os.PathLike) -> Path:
    """A graph file by path, or by name in config/graphs/ ('record_test' or 'record_test.yaml')."""
    try:
        return config_path(graph, 'graphs')
    except ConfigError as exc:
        raise GraphError(f'graph {exc}') from None


def _param_file(entry: str, graph_path: Path, source: str, key: str) -> Path:
    p = Path(entry)
    if not p.is_absolute() and (graph_path.parent / p).is_file():
        return (graph_path.parent / p).resolve()
    try:
        return config_path(entry).resolve()
    except ConfigError:
        raise GraphError(f'{source}: key {key!r}: parameter file {entry!r} not found (looked beside the graph '
                         f'and in config/). Fix: give a path relative to {graph_path.parent} or to config/') from None


def load_graph(graph: str | os.PathLike, args: dict | None = None) -> Graph:
    """Parse and check a graph file; args override graph.args defaults."""
    path = resolve_graph_path(graph)
    source = str(path)
    data = read_yaml(path)
    if not isinstance(data, dict) or 'nodes' not in data:
        raise GraphError(f'{source}: key \'nodes\': missing. Fix: list the nodes under nodes: [...]')
    unknown = set(data) - {'graph', 'nodes'}
    if unknown:
        raise GraphError(f'{source}: key {sorted(unknown)[0]!r}: unknown top-level key. Fix: use graph: and nodes:')
    header = _validate(data.get('graph') or {}, GRAPH_SCHEMA, source, 'graph')
    gargs = dict(header['args'])
    for k, v in (args or {}).items():
        if k not in gargs:
            raise GraphError(f'{source}: graph argument {k!r} is not declared. '
                             f'Fix: use one of {sorted(gargs) or "none"} or declare it under graph.args')
        gargs[k] = _like(gargs[k], v, source, k)
    header = _substitute(header, gargs, source, 'graph')
    if not isinstance(data['nodes'], list) or not data['nodes']:
        raise GraphError(f'{source}: key \'nodes\': expected a non-empty list of nodes. Fix: add node entries')
    nodes, names = [], set()
    for i, raw in enumerate(data['nodes']):
        key = f'nodes[{i}]'
        if not isinstance(raw, dict):
            raise GraphError(f'{source}: key {key!r}: expected a mapping with package and executable')
        spec = _validate(_substitute(raw, gargs, source, key), NODE_SCHEMA, source, key)
        if not _when_holds(spec['when'], gargs, source, key):
            continue
        name = spec['name'] or spec['executable']
        if not _NAME_RE.match(name):
            raise GraphError(f'{source}: key {key + ".name"!r}: {name!r} is not a valid ROS node name. '
                             f'Fix: letters, digits and _ , starting with a letter')
        if name in names:
            raise GraphError(f'{source}: key {key + ".name"!r}: node name {name!r} used twice. Fix: give each node its own name')
        names.add(name)
        params = []
        for j, entry in enumerate(spec['parameters']):
            pkey = f'{key}.parameters[{j}]'
            if isinstance(entry, dict):
                params.append(dict(entry))
            elif isinstance(entry, str):
                pfile = _param_file(entry, path, source, pkey)
                pdata = read_yaml(pfile) or {}
                if not isinstance(pdata, dict) or not any(
                        k in pdata and isinstance(pdata[k], dict) and 'ros__parameters' in pdata[k]
                        for k in (name, '/' + name, '/**')):
                    raise GraphError(f'{source}: key {pkey!r}: {pfile} has no {name}: {{ros__parameters: ...}} block. '
                                     f'Fix: add one (or a /** block), or rename the node')
                params.append(pfile)
            else:
                raise GraphError(f'{source}: key {pkey!r}: expected a mapping of parameters or a parameter file path')
        nodes.append(NodeSpec(
            name=name, package=spec['package'], executable=spec['executable'], parameters=params,
            remaps={str(k): str(v) for k, v in spec['remaps'].items()},
            use_sim_time=header['use_sim_time'] if spec['use_sim_time'] is None else spec['use_sim_time'],
            env={**{str(k): str(v) for k, v in header['env'].items()}, **{str(k): str(v) for k, v in spec['env'].items()}},
            args=[str(a) for a in spec['args']], end_of_run=spec['end_of_run'], stop_last=spec['stop_last'],
            required=is_recorder(spec['package'], spec['executable']) if spec['required'] is None else spec['required']))
    return Graph(name=header['name'] or path.stem, path=path, nodes=nodes, args=gargs,
                 use_sim_time=header['use_sim_time'], env={str(k): str(v) for k, v in header['env'].items()})


# Graph arguments that say what flew (copied into the run metadata under their own names).
RUN_ARGS = ('robot', 'task', 'attitude_controller', 'trajectory_controller', 'pacing', 'seed')
# The control nodes declare their defaults (and their gain set) from this config file.
CONTROL_CONFIG = 'control.yaml'


def _scenario_of(value: Any) -> Any:
    """The `scenario:` mapping of a scenario name (config/scenarios/) or path, else the value itself."""
    if not isinstance(value, str) or not value:
        return value
    try:
        data = read_yaml(config_path(value, 'scenarios'))
    except ConfigError:
        return value
    return data['scenario'] if isinstance(data, dict) and isinstance(data.get('scenario'), dict) else value


def graph_run_metadata(graph: Graph) -> dict:
    """Run metadata (flap_msgs_py.run_metadata) of a graph: its name and arguments, the scenario file
    it names (as flown), the RUN_ARGS, each node's inline parameters (parameter_overrides) and the
    gain set each control node runs (inline `gain_set`, else CONTROL_CONFIG's)."""
    from .run_metadata import run_metadata
    try:
        control = read_yaml(config_path(CONTROL_CONFIG)) or {}
    except ConfigError:
        control = {}
    overrides, gain_sets = {}, {}
    for n in graph.nodes:
        if is_recorder(n.package, n.executable):
            continue
        inline = {k: v for p in n.parameters if isinstance(p, dict) for k, v in p.items()}
        if inline:
            overrides[n.name] = inline
        # a control node, or a composed one whose inline parameters are keyed by its member nodes
        members = [(n.name, inline)] if not isinstance(control, dict) or n.name in control else \
            [(m, inline[m]) for m in control if isinstance(inline.get(m), dict)]
        for name, params in members:
            block = control.get(name) if isinstance(control, dict) else None
            default = (block.get('ros__parameters') or {}).get('gain_set') if isinstance(block, dict) else None
            if params.get('gain_set', default) is not None:
                gain_sets[name] = params.get('gain_set', default)
    return run_metadata('flap launch', scenario=_scenario_of(graph.args.get('scenario')), graph=graph.name,
                        graph_args=dict(graph.args), parameter_overrides=overrides, gain_sets=gain_sets or None,
                        **{k: graph.args[k] for k in RUN_ARGS if k in graph.args})


def add_recorder(graph: Graph, output_dir: str | os.PathLike) -> NodeSpec:
    """Add the recorder node (or point the graph's own recorder) at output_dir, with the graph's run
    metadata (graph_run_metadata, YAML) as its run_metadata parameter; returns it."""
    params = {'output_dir': str(output_dir),
              'run_metadata': yaml.safe_dump(graph_run_metadata(graph), sort_keys=False)}
    for n in graph.nodes:
        if is_recorder(n.package, n.executable):
            n.parameters.append(params)
            n.stop_last = True
            return n
    name = RECORDER_NAME if RECORDER_NAME not in {n.name for n in graph.nodes} else f'{RECORDER_NAME}_flap'
    rec = NodeSpec(name=name, package=RECORDER_PACKAGE, executable=RECORDER_EXECUTABLE,
                   parameters=[params], use_sim_time=graph.use_sim_time,
                   env=dict(graph.env), stop_last=True, required=True)
    graph.nodes.insert(0, rec)   # first: it sees the other nodes' first messages
    return rec
