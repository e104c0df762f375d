"""Process environment rules: DDS stays on this machine.

Every process the project starts calls `ensure_local_dds()` (or passes `local_dds_env()` to a child),
which sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless the user set it.
"""
from __future__ import annotations

import os

DISCOVERY_RANGE_VAR = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
DEFAULT_DISCOVERY_RANGE = 'LOCALHOST'


def ensure_local_dds(environ=None) -> dict:
    """Set ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST in environ (default os.environ) if unset."""
    env = os.environ if environ is None else environ
    if not env.get(DISCOVERY_RANGE_VAR):
        env[DISCOVERY_RANGE_VAR] = DEFAULT_DISCOVERY_RANGE
    return env


def local_dds_env(extra: dict | None = None) -> dict:
    """A copy of os.environ for a child process, with the local-DDS rule applied and extra merged."""
    env = dict(os.environ)
    if extra:
        env.update({k: str(v) for k, v in extra.items()})
    return ensure_local_dds(env)
