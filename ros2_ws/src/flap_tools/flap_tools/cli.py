"""`flap`: the project's one command. Each subcommand lives in the package that owns it.

The table below maps a subcommand to 'module:function'; the function takes the remaining argv
(list of str) and returns an exit code. Modules are imported only when their subcommand runs, so
`flap --help` is fast and a subcommand's dependencies load only when needed.
"""
from __future__ import annotations

import importlib
import sys

from flap_msgs_py.env import ensure_local_dds

SUBCOMMANDS = {
    'launch': ('flap_msgs_py.launcher:main', 'start a graph of node processes from a graph YAML'),
    'run': ('flap_tools.runner:main', 'embedded runner: a scenario without DDS, same MCAP layout'),
    'study': ('flap_sim.studies:main', 'aerodynamic studies (passive_rotation, induced_delay, trim, ...)'),
    'geometry': ('flap_sim.geometry:main', 'wing mesh -> strip table'),
    'analyze': ('flap_tools.analysis.cli:main', 'MCAP log -> metrics, plots, report'),
    'replay': ('flap_tools.analysis.replay:main', 'feed a log through the controllers open-loop'),
    'render': ('flap_tools.render:main', 'offscreen rendering of a logged flight'),
    'import': ('flap_tools.flight_import:main', "authors' .mat flight log -> bag folder"),
    'sweep': ('flap_tools.sweep.cli:main', 'parameter sweeps and Monte Carlo (local pool, Dask)'),
    'bench': ('flap_tools.cli:bench', 'benchmarks: aero, sim, control, ros, sweep, bag'),
    'demo': ('flap_tools.demo:main', 'the main job of `make demo`'),
    'warmup': ('flap_tools.warmup:main', 'compile the numba kernels once (make does it when it sets up .venv)'),
    'arm': ('flap_bridge.operator_cli:arm_main', 'arm the real-robot bridge (refused unless every input is fresh)'),
    'disarm': ('flap_bridge.operator_cli:disarm_main', 'disarm the bridge: motor stop, servos neutral'),
    'status': ('flap_bridge.operator_cli:status_main', "the bridge's status: state, reason, rates, link"),
    'bag': ('flap_msgs_py.bag:main', 'bag info PATH / bag recover PATH (a killed recording -> complete bag)'),
}

BENCHES = {
    'aero': 'flap_tools.bench.sim:aero_main',
    'sim': 'flap_tools.bench.sim:sim_main',
    'control': 'flap_tools.bench.control:control_main',
    'ros': 'flap_tools.bench.ros:main',
    'sweep': 'flap_tools.bench.sweep:main',
    'bag': 'flap_tools.bench.bag:bag_main',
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


def bench(argv: list[str]) -> int:
    """`flap bench NAME [options]`."""
    if not argv or argv[0] in ('-h', '--help'):
        print(f'usage: flap bench {{{",".join(BENCHES)}}} [options]')
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in BENCHES:
        print(f'flap bench: unknown benchmark {name!r}; choose one of {", ".join(BENCHES)}', file=sys.stderr)
        return 2
    return int(_load(BENCHES[name])(rest) or 0)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ensure_local_dds()
    if not argv or argv[0] in ('-h', '--help', 'help'):
        print(_usage())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in SUBCOMMANDS:
        print(f'flap: unknown command {name!r}\n\n{_usage()}', file=sys.stderr)
        return 2
    try:
        func = _load(SUBCOMMANDS[name][0])
    except (ImportError, AttributeError) as exc:
        print(f'flap {name}: not available in this installation ({exc})', file=sys.stderr)
        return 2
    return int(func(rest) or 0)


if __name__ == '__main__':
    sys.exit(main())
