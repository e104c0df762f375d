"""Fixtures of the bridge tests (the pty helper lives in bridge_pty.py, the fake QTM server in fake_qtm.py)."""
from __future__ import annotations

import copy

import pytest

from flap_bridge.config import load_bridge_config


@pytest.fixture
def bridge_cfg(tmp_path):
    """bridge.yaml as validated dict, with the serial port pointing at a link in tmp_path."""
    cfg = copy.deepcopy(load_bridge_config())
    cfg['serial']['port'] = str(tmp_path / 'ttyFLAP')
    return cfg
