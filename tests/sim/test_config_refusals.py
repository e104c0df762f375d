"""Config values that make no sense are refused when they are loaded, as a user sees it: the real
`flap run` and sim_node processes on a temporary copy of the config, exit status 2 and one line that
names the file, the key, the value and the fix; never a traceback."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from flap_msgs_py.config import config_path

FLAP = [sys.executable, '-m', 'flap_tools']
SIM_NODE = [sys.executable, '-m', 'flap_sim.sim_node']


def _one_line(r, stream: str, *names) -> str:
    """Exit 2, no traceback, one non-empty line on `stream` naming each of names; returns the line."""
    text = getattr(r, stream)
    assert 'Traceback' not in r.stdout + r.stderr, r.stdout + r.stderr
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert len(lines) == 1, text
    for n in names:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]


def _scenario(tmp_path: Path, **keys) -> Path:
    path = tmp_path / 'refused.yaml'
    path.write_text(yaml.safe_dump({'scenario': {'name': 'refused', 'duration': '0.02 s', **keys}}))
    return path


def _flap_run(tmp_path: Path, scenario: Path):
    return subprocess.run(FLAP + ['run', str(scenario), '--out', str(tmp_path / 'out'), '--no-progress'],
                          capture_output=True, text=True, timeout=240)


def _robot_copy(tmp_path: Path, pattern: str, replacement: str) -> Path:
    text = config_path('robot.yaml').read_text()
    bad, n = re.subn(pattern, replacement, text, count=1)
    assert n == 1, pattern
    path = tmp_path / 'robot_copy.yaml'
    path.write_text(bad)
    return path


_MISSPELT_STEP = {'command_steps': [{'t': '0.01 s', 'values': {'wing_bias_lft': 0.1}}]}


def test_a_command_step_naming_an_unknown_joint_is_refused_by_flap_run(tmp_path):
    sc = _scenario(tmp_path, **_MISSPELT_STEP)
    _one_line(_flap_run(tmp_path, sc), 'stderr', sc, 'scenario.command_steps[0].values', 'wing_bias_lft',
              "did you mean 'wing_bias_left'", 'Fix')


def test_a_command_step_naming_an_unknown_joint_is_a_fatal_line_of_sim_node(tmp_path):
    sc = _scenario(tmp_path, **_MISSPELT_STEP)
    r = subprocess.run(SIM_NODE + ['--ros-args', '-p', f'scenario:={sc}'], capture_output=True, text=True,
                       timeout=240)
    line = _one_line(r, 'stderr', '[FATAL]', 'sim_node', sc, 'wing_bias_lft', "did you mean 'wing_bias_left'")
    assert 'Fix' in line


@pytest.mark.parametrize('bad, why', [('[40.0, 0.0]', 'inverted'), ('[0.0, 0.0]', 'no positive frequency')])
def test_a_crank_frequency_range_that_is_inverted_or_not_positive_is_refused(tmp_path, bad, why):
    robot = _robot_copy(tmp_path, r'frequency_range: \[[^\]]*\]', f'frequency_range: {bad}')
    r = _flap_run(tmp_path, _scenario(tmp_path, robot=str(robot)))
    _one_line(r, 'stderr', robot, 'robot.drives.cranks[0].frequency_range', why, 'Fix')


@pytest.mark.parametrize('pattern, replacement, key, value', [
    (r'f_hover: [0-9.]+ Hz', 'f_hover: 25.0 Hz', 'robot.flight.f_hover', '25 Hz is outside frequency_band'),
    (r'frequency_band: \[[^\]]*\]', 'frequency_band: [17.9, 11.9]', 'robot.flight.frequency_band', '[17.9, 11.9]'),
])
def test_a_flight_block_whose_f_hover_is_off_its_band_or_whose_band_is_inverted_is_refused(
        tmp_path, pattern, replacement, key, value):
    robot = _robot_copy(tmp_path, pattern, replacement)
    r = _flap_run(tmp_path, _scenario(tmp_path, robot=str(robot)))
    _one_line(r, 'stderr', robot, key, value, 'Fix')
