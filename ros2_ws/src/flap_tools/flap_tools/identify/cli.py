"""`flap identify KIND ...`: identification commands, one module each (a command table, flap_tools.cli.dispatch)."""
from __future__ import annotations

import sys

SUBCOMMANDS = {
    'flight': ('flap_tools.identify.flight:main',
               "real flight logs -> fitted robot.yaml + bridge.yaml, fit report (PWM maps, delays, authority)"),
    'attitude': ('flap_tools.identify.attitude:main',
                 'free-flight frequency response of the attitude loop (simulator): crossover, phase margin, Bode'),
}


def main(argv: list[str] | None = None) -> int:
    from flap_tools.cli import dispatch
    return dispatch('flap identify', SUBCOMMANDS, list(sys.argv[1:] if argv is None else argv), 'identifications',
                    'identification')
