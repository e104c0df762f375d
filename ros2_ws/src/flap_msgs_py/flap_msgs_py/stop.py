"""Node processes stopped from outside end quietly.

The launcher stops a graph with SIGINT to every node's process group. A node may get it at any
point of its life: while its modules are still being imported (Python raises KeyboardInterrupt),
before rclpy installed its handlers, or while spinning (rclpy shuts its context down and the
executor raises ExternalShutdownException). Either one is the expected way for a node to end, not
a fault: `@quiet_on_stop` on a node's `main` turns both into exit code 0 without a traceback.
So that imports are covered too, a node's entry module imports nothing heavy at module level
(its imports live inside `main`).
"""
from __future__ import annotations

import functools
import signal
import sys
from typing import Callable


def _is_external_shutdown(exc: BaseException) -> bool:
    executors = sys.modules.get('rclpy.executors')
    return executors is not None and isinstance(exc, executors.ExternalShutdownException)


def quiet_on_stop(main: Callable[..., int]) -> Callable[..., int]:
    """main(...) with KeyboardInterrupt and rclpy's ExternalShutdownException ending it with 0."""
    @functools.wraps(main)
    def wrapper(*args, **kwargs) -> int:
        try:
            return main(*args, **kwargs)
        except KeyboardInterrupt:
            return 0
        except Exception as exc:
            if _is_external_shutdown(exc):
                return 0
            raise
    return wrapper


class StopSignals:
    """SIGINT / SIGTERM as a request that a node acts on at its own safe points.

    Code that a C library calls back into (numba compiling through llvmlite) cannot take a
    KeyboardInterrupt: raised inside such a callback, Python prints it as an ignored exception with
    its traceback and carries on. With StopSignals installed (and rclpy.init given
    SignalHandlerOptions.NO) the first signal only sets `requested`; `check()`, called where the node
    spins, raises KeyboardInterrupt there. A second signal raises at once.
    """

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM)):
        self.requested: int | None = None
        for s in signals:
            signal.signal(s, self._on_signal)

    def _on_signal(self, signum, _frame) -> None:
        if self.requested is not None:
            raise KeyboardInterrupt
        self.requested = signum

    def check(self) -> None:
        """KeyboardInterrupt if a stop was requested."""
        if self.requested is not None:
            raise KeyboardInterrupt
