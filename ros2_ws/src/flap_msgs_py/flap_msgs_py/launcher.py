"""`flap launch GRAPH.yaml`: start a graph of ROS 2 node processes described in YAML.

    flap launch config/graphs/record_test.yaml --record runs/rec      # bag: runs/rec/rec.mcap
    flap launch sim.yaml count:=50 --no-record                         # graph args, no recorder
    flap launch record_test.yaml --dry-run                             # print the commands only

Graph YAML (see config/graphs/record_test.yaml):

    graph:                       # optional
      name: record_test          # default: the file's stem
      use_sim_time: false        # default for every node
      env: {KEY: value}          # added to every node's environment
      args: {count: 20}          # graph arguments: `name:=value` on the command line; `$(arg name)` in values
    nodes:
      - name: talker             # node name (-r __node:=name); default: the executable
        package: flap_msgs_py
        executable: talker       # found at <prefix>/lib/<package>/<executable>
        parameters:              # inline mappings and/or parameter files (`node: {ros__parameters: ...}`)
          - {topic: /chatter, count: $(arg count)}
          - talker_params.yaml   # relative to the graph file, else to config/
        remaps: {/chatter: /talk}
        use_sim_time: true       # overrides the graph's
        env: {KEY: value}
        args: []                 # extra command-line arguments before --ros-args
        end_of_run: true         # the run ends (exit 0) when this node exits with 0
        stop_last: false         # stopped after the others (the recorder is)
        when: {layout: composed} # started only when every named graph argument has this value

Executables are looked up in every prefix of AMENT_PREFIX_PATH (colcon install folders), then in
this interpreter's prefix (the venv, where `make venv` puts console scripts at lib/<pkg>/<exe>).

The recorder (flap_bridge recorder_node) is added unless --no-record or the graph has one;
`--record DIR` names its bag folder (default runs/<graph>_<UTC time>).

Ending: Ctrl-C / SIGTERM (exit 0 once the nodes stopped), the end-of-run node exiting 0 (exit 0),
or any node exiting non-zero or by a signal (its name is printed; exit with its code, 128+signal
for a signal). A node that exits 0 while not marked end_of_run just ends; when no node but
stop_last ones remains, the run ends. Stopping: SIGINT to each node's process group (others first,
stop_last ones after), SIGTERM after sigint_timeout_s, SIGKILL after sigterm_timeout_s
(config/launcher.yaml). Each child has its own process group and PR_SET_PDEATHSIG=SIGTERM, so the
nodes end even if the launcher is killed with SIGKILL. Every child gets local_dds_env().
"""
from __future__ import annotations

import argparse
import ctypes
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import yaml

from .config import ConfigError, Field, config_path, load_config, read_yaml, validate
from .env import local_dds_env

RECORDER_PACKAGE = 'flap_msgs_py'
RECORDER_EXECUTABLE = 'recorder_node'
RECORDER_NAME = 'recorder'
LAUNCHER_CONFIG = 'launcher.yaml'
_PR_SET_PDEATHSIG = 1   # linux/prctl.h

LAUNCHER_SCHEMA = {
    'sigint_timeout_s': Field(float, unit='s', range=(0.0, 600.0)),
    'sigterm_timeout_s': Field(float, unit='s', range=(0.0, 600.0)),
    'poll_period_s': Field(float, unit='s', range=(0.001, 10.0)),
    'output_dir': Field(str),
}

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
    'when': Field(dict, default={}),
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
    p = Path(graph)
    if p.is_file():
        return p
    name = p.name if p.suffix in ('.yaml', '.yml') else p.name + '.yaml'
    candidate = config_path(str(Path('graphs') / name))
    if candidate.is_file():
        return candidate
    raise GraphError(f'graph {str(graph)!r}: no such file (also looked for {candidate}). '
                     f'Fix: give a path to a graph YAML or a name in config/graphs/')


def _param_file(entry: str, graph_path: Path, source: str, key: str) -> Path:
    p = Path(entry)
    for candidate in ([p] if p.is_absolute() else [graph_path.parent / p, config_path(entry), p]):
        if candidate.is_file():
            return candidate.resolve()
    raise GraphError(f'{source}: key {key!r}: parameter file {entry!r} not found (looked beside the graph '
                     f'and in config/). Fix: give a path relative to {graph_path.parent} or to config/')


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
            args=[str(a) for a in spec['args']], end_of_run=spec['end_of_run'], stop_last=spec['stop_last']))
    return Graph(name=header['name'] or path.stem, path=path, nodes=nodes, args=gargs,
                 use_sim_time=header['use_sim_time'], env={str(k): str(v) for k, v in header['env'].items()})


def add_recorder(graph: Graph, output_dir: str | os.PathLike) -> NodeSpec:
    """Add the recorder node (or point the graph's own recorder) at output_dir; returns it."""
    for n in graph.nodes:
        if n.package == RECORDER_PACKAGE and n.executable == RECORDER_EXECUTABLE:
            n.parameters.append({'output_dir': str(output_dir)})
            n.stop_last = True
            return n
    name = RECORDER_NAME if RECORDER_NAME not in {n.name for n in graph.nodes} else f'{RECORDER_NAME}_flap'
    rec = NodeSpec(name=name, package=RECORDER_PACKAGE, executable=RECORDER_EXECUTABLE,
                   parameters=[{'output_dir': str(output_dir)}], use_sim_time=graph.use_sim_time,
                   env=dict(graph.env), stop_last=True)
    graph.nodes.insert(0, rec)   # first: it sees the other nodes' first messages
    return rec


# ------------------------------------------------------------------ executables and commands

def search_prefixes() -> list[Path]:
    """Install prefixes searched for <prefix>/lib/<pkg>/<exe>: AMENT_PREFIX_PATH, then sys.prefix."""
    out = []
    for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]:
        if p and Path(p) not in out:
            out.append(Path(p))
    return out


def find_executable(package: str, executable: str) -> Path:
    """Where `ros2 run package executable` would find it."""
    tried = []
    for prefix in search_prefixes():
        candidate = prefix / 'lib' / package / executable
        tried.append(str(candidate))
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    raise GraphError(f'executable {executable!r} of package {package!r} not found (looked at {", ".join(tried)}). '
                     f'Fix: run `make venv` (or `colcon build` and source install/setup.bash), and check the '
                     f'console_scripts of {package}/setup.py')


def _param_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return list(value)
    return value


def write_inline_params(node: NodeSpec, folder: Path) -> list[Path]:
    """Parameter files for the node: given files as they are, inline mappings written to folder."""
    files = []
    for i, entry in enumerate(node.parameters):
        if isinstance(entry, dict):
            p = folder / f'{node.name}_{i}.yaml'
            p.write_text(yaml.safe_dump({node.name: {'ros__parameters': {k: _param_value(v) for k, v in entry.items()}}},
                                        sort_keys=False), encoding='utf-8')
            files.append(p)
        else:
            files.append(Path(entry))
    return files


def node_command(node: NodeSpec, param_files: list[Path], executable: Path | None = None) -> list[str]:
    """argv of a node: exe [args] --ros-args -r __node:=name --params-file F... -r from:=to -p use_sim_time:=..."""
    exe = executable or find_executable(node.package, node.executable)
    cmd = [str(exe), *node.args, '--ros-args', '-r', f'__node:={node.name}']
    for f in param_files:
        cmd += ['--params-file', str(f)]
    for src, dst in node.remaps.items():
        cmd += ['-r', f'{src}:={dst}']
    cmd += ['-p', f'use_sim_time:={"true" if node.use_sim_time else "false"}']
    return cmd


try:   # loaded here, not in the child: no dlopen between fork and exec
    _LIBC = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith('linux') else None
except OSError:
    _LIBC = None


def _child_setup(parent_pid: int):
    """preexec_fn: die with the launcher (PR_SET_PDEATHSIG), own process group set by start_new_session."""
    def setup():
        if _LIBC is not None:
            _LIBC.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        if os.getppid() != parent_pid:   # the launcher died before prctl took effect
            os._exit(1)
    return setup


# ------------------------------------------------------------------ running

class _Proc:
    def __init__(self, node: NodeSpec, popen: subprocess.Popen, reader: threading.Thread):
        self.node, self.popen, self.reader = node, popen, reader
        self.returncode: int | None = None
        self.stopping = False


def _describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f'killed by {signal.Signals(-code).name}'
        except ValueError:
            return f'killed by signal {-code}'
    return f'exit code {code}'


def _exit_status(code: int) -> int:
    return 128 - code if code < 0 else (code or 1)


class Launcher:
    """Runs a Graph; `run()` returns the exit code. Output lines go to `out` prefixed with [name]."""

    def __init__(self, graph: Graph, settings: dict, out=None, workdir: Path | None = None):
        self.graph, self.settings = graph, settings
        self.out = out or sys.stdout
        self._lock = threading.Lock()
        self._procs: list[_Proc] = []
        self._signal: int | None = None
        self._tmp = tempfile.TemporaryDirectory(prefix=f'flap_launch_{graph.name}_')
        self.workdir = workdir

    def say(self, text: str) -> None:
        with self._lock:
            print(f'[flap launch] {text}', file=self.out, flush=True)

    def _pump(self, name: str, stream) -> None:
        width = max(len(n.name) for n in self.graph.nodes)
        for raw in iter(stream.readline, b''):
            line = raw.decode('utf-8', 'replace').rstrip('\n')
            with self._lock:
                print(f'[{name:<{width}}] {line}', file=self.out, flush=True)
        stream.close()

    def commands(self) -> list[tuple[NodeSpec, list[str], dict]]:
        folder = Path(self._tmp.name)
        out = []
        for node in self.graph.nodes:
            env = local_dds_env({'PYTHONUNBUFFERED': '1', **node.env})
            out.append((node, node_command(node, write_inline_params(node, folder)), env))
        return out

    def start(self) -> None:
        cmds = self.commands()        # resolve every executable before starting anything
        # Every fork happens before any output thread exists (preexec_fn in a threaded parent is unsafe).
        for node, cmd, env in cmds:
            popen = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     env=env, cwd=self.workdir, start_new_session=True,
                                     preexec_fn=_child_setup(os.getpid()))
            reader = threading.Thread(target=self._pump, args=(node.name, popen.stdout), daemon=True)
            self._procs.append(_Proc(node, popen, reader))
            self.say(f'started {node.name} (pid {popen.pid}): {" ".join(cmd)}')
        for p in self._procs:
            p.reader.start()

    def _on_signal(self, signum, _frame) -> None:
        if self._signal is None:
            self._signal = signum
        else:   # a second Ctrl-C: stop harder now
            for p in self._procs:
                self._kill(p, signal.SIGKILL)

    @staticmethod
    def _kill(p: _Proc, sig: int) -> None:
        try:
            os.killpg(p.popen.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    def _poll(self) -> list[_Proc]:
        ended = []
        for p in self._procs:
            if p.returncode is None:
                code = p.popen.poll()
                if code is not None:
                    p.returncode = code
                    ended.append(p)
        return ended

    def _wait(self, procs: list[_Proc], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._poll()
            if all(p.returncode is not None for p in procs):
                return True
            time.sleep(self.settings['poll_period_s'])
        self._poll()
        return all(p.returncode is not None for p in procs)

    def stop(self) -> None:
        """Stop every node: others first, then stop_last ones; SIGINT -> SIGTERM -> SIGKILL; then the groups."""
        for group in ([p for p in self._procs if not p.node.stop_last], [p for p in self._procs if p.node.stop_last]):
            live = [p for p in group if p.returncode is None]
            for sig, timeout in ((signal.SIGINT, self.settings['sigint_timeout_s']),
                                 (signal.SIGTERM, self.settings['sigterm_timeout_s']),
                                 (signal.SIGKILL, self.settings['sigterm_timeout_s'])):
                live = [p for p in live if p.returncode is None]
                if not live:
                    break
                if sig != signal.SIGINT:
                    self.say(f'{", ".join(p.node.name for p in live)} still running: sending {signal.Signals(sig).name}')
                for p in live:
                    p.stopping = True
                    self._kill(p, sig)
                self._wait(live, timeout)
        for p in self._procs:          # whatever the nodes started themselves
            self._kill(p, signal.SIGKILL)
            if p.returncode is None:
                p.returncode = p.popen.wait()
            if p.reader.ident is not None:      # started
                p.reader.join(timeout=2.0)

    def run(self) -> int:
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        code = 0
        try:
            self.start()
            watched = [p for p in self._procs if not p.node.stop_last]
            while True:
                if self._signal is not None:
                    self.say(f'{signal.Signals(self._signal).name} received: stopping the graph')
                    break
                ended = self._poll()
                crashed = [p for p in ended if p.returncode != 0]
                if crashed:        # a crash wins over an end of run seen in the same poll
                    for p in crashed:
                        self.say(f'node {p.node.name!r} crashed ({_describe_exit(p.returncode)}): stopping the graph')
                    code = _exit_status(crashed[0].returncode)
                    break
                finished = [p for p in ended if p.node.end_of_run]
                for p in ended:
                    if not p.node.end_of_run:
                        self.say(f'node {p.node.name!r} finished (exit code 0)')
                if finished:
                    self.say(f'end of run: node {finished[0].node.name!r} finished (exit code 0)')
                    break
                if watched and all(p.returncode is not None for p in watched):
                    self.say('every node has finished')
                    break
                time.sleep(self.settings['poll_period_s'])
        finally:
            self.stop()
            for s, h in old.items():
                signal.signal(s, h)
            self._tmp.cleanup()
        for p in self._procs:
            if p.stopping and p.returncode not in (0, None) and code == 0:
                self.say(f'note: {p.node.name} ended with {_describe_exit(p.returncode)} while stopping')
        return code


def launcher_settings() -> dict:
    """config/launcher.yaml, checked."""
    return load_config(config_path(LAUNCHER_CONFIG), LAUNCHER_SCHEMA, section='launcher')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='flap launch', description='start a graph of node processes from a graph YAML')
    parser.add_argument('graph', help='graph YAML file, or a name in config/graphs/')
    parser.add_argument('graph_args', nargs='*', metavar='name:=value', help='graph arguments (graph.args)')
    parser.add_argument('--record', metavar='DIR', help='bag folder for the recorder (DIR/<DIR name>.mcap + metadata.yaml)')
    parser.add_argument('--no-record', action='store_true', help='do not add the recorder')
    parser.add_argument('--dry-run', action='store_true', help='print the node commands and exit')
    parser.add_argument('--sigint-timeout-s', type=float, metavar='S',
                        help='wait after SIGINT before SIGTERM (default: config/launcher.yaml)')
    parser.add_argument('--sigterm-timeout-s', type=float, metavar='S',
                        help='wait after SIGTERM before SIGKILL (default: config/launcher.yaml)')
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if ns.record and ns.no_record:
        parser.error('--record and --no-record exclude each other')
    try:
        settings = launcher_settings()
        overrides = {k: v for k, v in (('sigint_timeout_s', ns.sigint_timeout_s),
                                       ('sigterm_timeout_s', ns.sigterm_timeout_s)) if v is not None}
        settings = validate({**settings, **overrides}, LAUNCHER_SCHEMA, 'command line')
        graph = load_graph(ns.graph, parse_arg_overrides(ns.graph_args))
        bag_dir = None
        if not ns.no_record:
            bag_dir = Path(ns.record) if ns.record else (
                Path(settings['output_dir']) / f'{graph.name}_{datetime.now(timezone.utc).strftime("%Y_%m_%d-%H_%M_%S")}')
            bag_dir = bag_dir.resolve()
            if (bag_dir / f'{bag_dir.name}.mcap').exists() or (bag_dir / 'metadata.yaml').exists():
                raise GraphError(f'--record {bag_dir}: a bag is already there. Fix: choose a new folder (nothing was overwritten)')
            add_recorder(graph, bag_dir)
        for node in graph.nodes:      # a missing executable fails here, before anything starts
            find_executable(node.package, node.executable)
        launcher = Launcher(graph, settings)
        if ns.dry_run:
            for node, cmd, _ in launcher.commands():
                print(f'{node.name}: {" ".join(cmd)}')
            return 0
    except ConfigError as exc:
        print(f'flap launch: {exc}', file=sys.stderr)
        return 2
    code = launcher.run()
    if bag_dir is not None:
        launcher.say(f'bag: {bag_dir}' + ('' if (bag_dir / 'metadata.yaml').exists() else ' (incomplete: no metadata.yaml)'))
    launcher.say(f'exit code {code}')
    return code


if __name__ == '__main__':
    sys.exit(main())
