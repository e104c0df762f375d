"""`flap identify KIND ...`: identification commands, one module each (the same table form as flap_tools.cli)."""
from __future__ import annotations

import importlib
import sys

from flap_msgs_py.errors import did_you_mean

SUBCOMMANDS = {
    'flight': ('flap_tools.identify.flight:main',
               "real flight logs -> fitted robot.yaml + bridge.yaml, fit report (PWM maps, delays, authority)"),
    'attitude': ('flap_tools.identify.attitude:main',
                 'free-flight frequency response of the attitude loop (simulator): crossover, phase margin, Bode'),
}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ('-h', '--help'):
        width = max(len(k) for k in SUBCOMMANDS)
        print('usage: flap identify {' + ','.join(SUBCOMMANDS) + '} [options]\n\nidentifications:')
        for name, (_, doc) in SUBCOMMANDS.items():
            print(f'  {name:<{width}}  {doc}')
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in SUBCOMMANDS:
        print(f'flap identify: unknown identification {name!r}{did_you_mean(name, SUBCOMMANDS)}; choose one of '
              f'{", ".join(SUBCOMMANDS)}', file=sys.stderr)
        return 2
    module, func = SUBCOMMANDS[name][0].split(':')
    return int(getattr(importlib.import_module(module), func)(rest) or 0)
