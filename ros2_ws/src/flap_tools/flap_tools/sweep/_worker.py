"""Start-up of a sweep worker process. Imports nothing heavy: it runs before numpy loads there."""
from __future__ import annotations

import os

# One thread per math library per worker: the pool already uses every core.
THREAD_VARS = ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS', 'NUMBA_NUM_THREADS')


def worker_env() -> dict:
    """Variables a worker sets before it imports anything else (the user's own settings win)."""
    env = {v: os.environ.get(v, '1') for v in THREAD_VARS}
    env['MPLBACKEND'] = os.environ.get('MPLBACKEND', 'Agg')
    return env


def init(env: dict) -> None:
    """Pool initializer: apply worker_env() and the local-DDS rule; leave Ctrl-C to the parent
    (it records what finished and stops the workers), so workers ignore SIGINT."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for k, v in env.items():
        os.environ.setdefault(k, v)
    from flap_msgs_py.env import ensure_local_dds

    ensure_local_dds()
