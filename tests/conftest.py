"""Session-wide test environment: DDS stays on loopback and each session has its own domain.

- ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (unless the user set it), so no discovery traffic leaves
  the machine.
- ROS_DOMAIN_ID is drawn at random per session (unless FLAP_TEST_DOMAIN_ID is given), so parallel
  runs do not cross-talk.
- PYTHONPATH names this checkout's package folders, so child processes import the code under test.
"""
from __future__ import annotations

import os
import random
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SRC_DIRS = [REPO / 'ros2_ws' / 'src' / p for p in ('flap_msgs_py', 'flap_sim', 'flap_control', 'flap_bridge', 'flap_tools')]
SHARED = REPO.parent / 'shared'

if not os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'):
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# Domain ids 0..101 are valid for Fast DDS on one machine with the default port mapping; avoid 0.
os.environ['ROS_DOMAIN_ID'] = os.environ.get('FLAP_TEST_DOMAIN_ID') or str(random.SystemRandom().randint(1, 101))
os.environ['PYTHONPATH'] = os.pathsep.join([str(p) for p in SRC_DIRS] + [os.environ.get('PYTHONPATH', '')]).rstrip(os.pathsep)
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture(scope='session')
def repo_root() -> Path:
    """The checkout under test."""
    return REPO


@pytest.fixture(scope='session')
def reference_dir() -> Path:
    """../shared/reference: the authors' geometry and flight logs (read-only)."""
    ref = SHARED / 'reference'
    if not ref.is_dir():
        pytest.skip(f'reference data not found at {ref}: these tests need ../shared/reference beside the checkout')
    return ref
