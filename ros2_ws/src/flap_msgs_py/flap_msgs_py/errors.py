"""User errors: one exception base and one way to report them.

A `UserError` is a mistake in what the user gave (a config value, a file, a name on the command line),
not a bug: its message names the file, the key, the value and the fix. Every `flap` command and node
reports one the same way, through `report_errors`: one line on stderr, `PROG: message`, exit status
2, no traceback. A closed stdout (`flap bag info RUN | head`) ends the command quietly.

    from flap_msgs_py.errors import UserError, report_errors, did_you_mean
    raise UserError(f'{path}: key {key!r}: ... Fix: ...')
    sys.exit(report_errors('sim_node', main, argv))
"""
from __future__ import annotations

import difflib
import os
import sys
from typing import Callable, Iterable

USER_ERROR_EXIT = 2
BROKEN_PIPE_EXIT = 141        # 128 + SIGPIPE, what a process killed by the closed pipe reports


class UserError(Exception):
    """A mistake in the user's input; the message (one line) names what is wrong and the fix."""


def did_you_mean(name, known: Iterable) -> str:
    """' (did you mean 'x'?)' for the closest names in known, or '' when none is close."""
    known = [str(k) for k in known]
    close = difflib.get_close_matches(str(name), known, n=3, cutoff=0.6)
    if not close:
        return ''
    return ' (did you mean ' + ' or '.join(repr(c) for c in close) + '?)'


def one_line(exc: BaseException) -> str:
    """The exception's message on one line (whitespace runs, newlines included, become one space)."""
    return ' '.join(str(exc).split()) or type(exc).__name__


def user_error_types() -> tuple:
    """The exceptions reported as user errors: UserError (ConfigError, BagError, ... derive from it)
    and a missing file the user named."""
    return (UserError, FileNotFoundError)


def _quiet_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush raises no second BrokenPipeError."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def report_errors(prog: str, func: Callable, *args) -> int:
    """func(*args) as an exit status: its return value (None = 0), 2 after a user error (one line on
    stderr), 141 on a closed stdout, 130 on Ctrl-C."""
    try:
        return int(func(*args) or 0)
    except user_error_types() as exc:
        try:
            sys.stdout.flush()
        except (BrokenPipeError, ValueError):
            _quiet_stdout()
        print(f'{prog}: {one_line(exc)}', file=sys.stderr, flush=True)
        return USER_ERROR_EXIT
    except BrokenPipeError:
        _quiet_stdout()
        return BROKEN_PIPE_EXIT
    except KeyboardInterrupt:
        print(f'{prog}: interrupted', file=sys.stderr, flush=True)
        return 130
