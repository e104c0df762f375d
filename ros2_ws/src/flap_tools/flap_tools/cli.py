"""`flap`: the project's one command. Each subcommand lives in the package that owns it.

The table below maps a subcommand to 'module:function'; the function takes the remaining argv
(list of str) and returns an exit code. Modules are imported only when their subcommand runs, so
`flap --help` is fast and a subcommand's dependencies load only when needed. A user error
(flap_msgs_py.errors.UserError: ConfigError, BagError, ...) ends any subcommand the same way: one
line on stderr naming the file, key, value and fix, exit 2 (flap_msgs_py.errors.report_errors).
`flap --version` prints the package version and, in a git checkout, the commit.
"""
from __future__ import annotations

import importlib
import subprocess
import sys

from flap_msgs_py.env import ensure_local_dds
from flap_msgs_py.errors import did_you_mean, report_errors

SUBCOMMANDS = {
    'launch': ('flap_msgs_py.launcher:main', 'start a graph of node processes from a graph YAML'),
    'run': ('flap_tools.runner:main', 'embedded runner: a scenario without DDS, same MCAP layout'),
    'study': ('flap_sim.studies:main', 'aerodynamic studies (passive_rotation, induced_delay, trim, ...)'),
    'geometry': ('flap_sim.geometry:main', 'wing mesh -> strip table'),
    'urdf': ('flap_sim.urdf:main', "a robot's URDF (robot_description) from its config"),
    'analyze': ('flap_tools.analysis.cli:main', 'MCAP log -> metrics, plots, report'),
    'replay': ('flap_tools.analysis.replay:main', 'feed a log through the controllers open-loop'),
    'render': ('flap_tools.render:main', 'offscreen rendering of a logged flight'),
    'import': ('flap_tools.flight_import:main', "authors' .mat flight log -> bag folder"),
    'predict': ('flap_tools.identify.predict:main', 'open-loop prediction of a real flight by the simulator, with baselines'),
    'identify': ('flap_tools.identify.cli:main', 'identification: real flight logs (flap identify flight), attitude loop margins (attitude)'),
    'sweep': ('flap_tools.sweep.cli:main', 'parameter sweeps and Monte Carlo (local pool, Dask)'),
    'bench': ('flap_tools.cli:bench', 'benchmarks: aero, sim, control, ros, sweep, bag'),
    'demo': ('flap_tools.demo:main', 'the main job of `make demo`'),
    'warmup': ('flap_tools.warmup:main', 'compile the numba kernels once (make does it when it sets up .venv)'),
    'arm': ('flap_bridge.operator_node:arm_main', 'arm the real-robot bridge (refused unless every input is fresh)'),
    'disarm': ('flap_bridge.operator_node:disarm_main', 'disarm the bridge: motor stop, servos neutral'),
    'status': ('flap_bridge.operator_node:status_main', "the bridge's status: state, reason, rates, link"),
    'preflight': ('flap_bridge.preflight:main', 'go/no-go checks of mocap, bridge, channel map and controllers'),
    'calibrate': ('flap_bridge.calibrate:main', 'fit a channel\'s us_per_unit and center from measured steps'),
    'bag': ('flap_msgs_py.bag.cli:main', 'bag info PATH / bag recover PATH (a killed recording -> complete bag)'),
}

BENCHES = {
    'aero': ('flap_tools.bench.sim:aero_main', 'blade-element kernel speed (numba batch against numpy)'),
    'sim': ('flap_tools.bench.sim:sim_main', "embedded runner's real-time factor and per-step cost split"),
    'control': ('flap_tools.bench.control:control_main', 'controller comparison tables (tau1-3, u_t1-3) in closed loop'),
    'ros': ('flap_tools.bench.ros:main', 'closed-loop ROS graph, per-node and composed: lockstep and realtime figures'),
    'sweep': ('flap_tools.bench.sweep:main', 'sweep throughput: local pool against a serial loop, Dask overhead'),
    'bag': ('flap_tools.bench.bag:bag_main', 'bag writer and reader speed against baselines'),
    'gym': ('flap_tools.bench.gym:gym_main', 'Gymnasium env steps/s and real-time factor against the embedded runner'),
}


def _load(target: str):
    module, func = target.split(':')
    return getattr(importlib.import_module(module), func)


def _usage() -> str:
    width = max(len(k) for k in SUBCOMMANDS)
    lines = ['usage: flap <command> [options]', '', 'commands:']
    lines += [f'  {name:<{width}}  {doc}' for name, (_, doc) in SUBCOMMANDS.items()]
    lines += ['', "run 'flap <command> --help' for a command's options"]
    return '\n'.join(lines)


def table_usage(prog: str, table: dict, heading: str) -> str:
    """The usage text of a command table {name: ('module:function', one-line doc)}."""
    width = max(len(k) for k in table)
    lines = [f'usage: {prog} {{{",".join(table)}}} [options]', '', f'{heading}:']
    lines += [f'  {name:<{width}}  {doc}' for name, (_, doc) in table.items()]
    lines += ['', f"run '{prog} <name> --help' for its options"]
    return '\n'.join(lines)


def dispatch(prog: str, table: dict, argv: list[str], heading: str, what: str) -> int:
    """Run the entry of table that argv[0] names with the rest of argv; no name: the usage (exit 2, or 0
    for --help); an unknown name: one line with the closest names (exit 2)."""
    if not argv or argv[0] in ('-h', '--help'):
        print(table_usage(prog, table, heading))
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in table:
        print(f'{prog}: unknown {what} {name!r}{did_you_mean(name, table)}; choose one of {", ".join(table)}',
              file=sys.stderr)
        return 2
    return int(_load(table[name][0])(rest) or 0)


def bench(argv: list[str]) -> int:
    """`flap bench NAME [options]`."""
    return dispatch('flap bench', BENCHES, argv, 'benchmarks', 'benchmark')


def version_text() -> str:
    """'flap VERSION' and, when the package runs from a git checkout, '(commit HASH[, modified])'."""
    from importlib.metadata import PackageNotFoundError, version

    from flap_msgs_py.config import repo_root
    try:
        text = f'flap {version("flap-tools")}'
    except PackageNotFoundError:
        text = 'flap (version unknown: flap-tools is not installed)'
    root = repo_root()
    if root is None:
        return text
    try:
        commit = subprocess.run(['git', '-C', str(root), 'rev-parse', '--short=12', 'HEAD'], capture_output=True,
                                text=True, timeout=10)
        dirty = subprocess.run(['git', '-C', str(root), 'status', '--porcelain', '--untracked-files=no'],
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return text
    if commit.returncode != 0 or not commit.stdout.strip():
        return text
    return f'{text} (commit {commit.stdout.strip()}{", modified" if dirty.stdout.strip() else ""})'


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ensure_local_dds()
    if not argv or argv[0] in ('-h', '--help', 'help'):
        print(_usage())
        return 0 if argv else 2
    if argv[0] in ('--version', '-V'):
        print(version_text())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in SUBCOMMANDS:
        print(f'flap: unknown command {name!r}{did_you_mean(name, SUBCOMMANDS)}\n\n{_usage()}', file=sys.stderr)
        return 2
    try:
        func = _load(SUBCOMMANDS[name][0])
    except (ImportError, AttributeError) as exc:
        print(f'flap {name}: not available in this installation ({exc})', file=sys.stderr)
        return 2
    return report_errors(f'flap {name}', func, rest)


if __name__ == '__main__':
    sys.exit(main())
