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
        required: false          # the run cannot go on without it: its ending, even with exit code 0,
                                 # ends the graph (exit 1). Default: true for the recorder, false otherwise.
                                 # A required node is not restarted: a restarted recorder would begin a
                                 # second bag in the same folder; the run ends instead and says why.
        when: {layout: composed} # started only when every named graph argument has this value

Executables are looked up in every prefix of AMENT_PREFIX_PATH (colcon install folders), then in
this interpreter's prefix (the venv, where `make venv` puts console scripts at lib/<pkg>/<exe>).

The recorder (flap_msgs_py recorder_node) is added unless --no-record or the graph has one;
`--record DIR` names its bag folder (default runs/<graph>_<UTC time>).

Ending: Ctrl-C / SIGTERM (exit 0 once the nodes stopped), the end-of-run node exiting 0 (exit 0),
or any node exiting non-zero or by a signal (its name is printed; exit with its code, 128+signal
for a signal), a required node ending with exit code 0 (its name is printed; exit 1). A node that
exits 0 while neither end_of_run nor required just ends; when no node but stop_last ones remains,
the run ends. Stopping: SIGINT to each node's process group (others first,
stop_last ones after), SIGTERM after sigint_timeout_s, SIGKILL after sigterm_timeout_s
(config/launcher.yaml). Each child has its own process group and PR_SET_PDEATHSIG=SIGTERM, so the
nodes end even if the launcher is killed with SIGKILL. Every child gets local_dds_env().
"""
from __future__ import annotations

import argparse
import ctypes
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import yaml

from .config import ConfigError, Field, config_path, load_config, validate
from .env import local_dds_env
from .graph import Graph, GraphError, NodeSpec, add_recorder, load_graph, parse_arg_overrides

LAUNCHER_CONFIG = 'launcher.yaml'
_PR_SET_PDEATHSIG = 1   # linux/prctl.h
REQUIRED_ENDED_EXIT = 1  # the launcher's exit status when a required node ended with exit code 0

LAUNCHER_SCHEMA = {
    'sigint_timeout_s': Field(float, unit='s', range=(0.0, 600.0)),
    'sigterm_timeout_s': Field(float, unit='s', range=(0.0, 600.0)),
    'poll_period_s': Field(float, unit='s', range=(0.001, 10.0)),
    'output_dir': Field(str),
}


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
    return 128 - code if code < 0 else (code or REQUIRED_ENDED_EXIT)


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
                lost = [p for p in ended if p.node.required and not p.node.end_of_run]
                if lost:
                    self.say(f'required node {lost[0].node.name!r} ended (exit code 0) while the graph ran: '
                             f'stopping the graph (exit {REQUIRED_ENDED_EXIT})')
                    code = REQUIRED_ENDED_EXIT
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
