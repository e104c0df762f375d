"""`flap replay`: a log of the embedded runner replayed through the same ControlStack settings gives
exactly its commands (every replayed message byte-identical to the recorded one); a real flight
replays through two attitude controllers on the same inputs."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from flap_tools.analysis.replay import replay_topic, run_replay
from flap_msgs_py import contract as C
from flap_msgs_py.bag import open_bag

SCENARIO = 'attitude_a'       # config/scenarios: task a, tau3, ground off


@pytest.fixture(scope='module')
def runner_bag(tmp_path_factory):
    from flap_tools.runner import run_scenario
    out = tmp_path_factory.mktemp('runner') / 'replay_a'
    res = run_scenario(SCENARIO, out_dir=out, duration_s=0.3, seed=3)
    assert res.success, res.end_detail
    return out


def _msgs(folder, topic):
    # decoded, not raw: rclpy's serializer leaves padding bytes uninitialised, so equal messages
    # need not be equal bytes
    return [(t, m) for tp, t, m in open_bag(folder).messages([topic]) if tp == topic]


def test_replaying_a_runner_log_reproduces_its_commands_exactly(runner_bag, tmp_path):
    res = run_replay(runner_bag, 'tau3', tmp_path / 'rep', mode='stack', task='a')
    assert res['identical'] is True
    # the CLI takes the task and controllers from the scenario the runner ran
    r = subprocess.run([sys.executable, '-m', 'flap_tools', 'replay', str(runner_bag), '--scenario', SCENARIO,
                        '--out', str(tmp_path / 'cli')], capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    assert 'identical overall: True' in r.stdout
    for j in (C.JOINT_WING_BIAS_LEFT, C.JOINT_WING_BIAS_RIGHT, C.JOINT_RUDDER, C.JOINT_FLAP_FREQUENCY):
        d = res['joints'][j]
        assert d['max_abs_diff'] == 0.0 and d['samples_recorded'] == d['samples_replayed'] > 20
    # every controller output, field for field and at the same log times
    for topic in (C.ACTUATOR_COMMAND.name, C.TORQUE_COMMAND.name, C.SETPOINT_ATTITUDE.name, C.IMU_FILTERED.name,
                  C.ODOM.name):
        rec = _msgs(runner_bag, topic)
        rep = _msgs(tmp_path / 'rep', replay_topic('tau3', topic))
        assert rec and rep == rec, topic
    # the replay bag keeps every recorded message too
    counts = open_bag(tmp_path / 'rep').count()
    for topic, n in open_bag(runner_bag).count().items():
        assert counts[topic] == n


def test_replay_with_another_controller_differs_and_is_reported(runner_bag, tmp_path):
    res = run_replay(runner_bag, 'tau1', tmp_path / 'rep1', mode='stack', task='a')
    assert res['identical'] is False
    assert res['joints'][C.JOINT_WING_BIAS_LEFT]['max_abs_diff'] > 0.0
    saved = json.loads((tmp_path / 'rep1' / 'replay.json').read_text())
    assert saved['controller'] == 'tau1' and 't_s' not in saved['joints'][C.JOINT_RUDDER]


@pytest.mark.slow
def test_real_flight_replays_through_tau3_and_tau1(imported_tau3, tmp_path):
    for ctl in ('tau3', 'tau1'):
        r = subprocess.run([sys.executable, '-m', 'flap_tools', 'replay', str(imported_tau3), '--controller', ctl,
                            '--out', str(tmp_path / ctl)], capture_output=True, text=True, timeout=180)
        assert r.returncode == 0, r.stderr
        res = json.loads((tmp_path / ctl / 'replay.json').read_text())
        assert res['mode'] == 'attitude' and res['duplicate_rows_skipped'] > 0
        for j in (C.JOINT_WING_BIAS_LEFT, C.JOINT_WING_BIAS_RIGHT, C.JOINT_RUDDER):
            d = res['joints'][j]
            # the replayed controller fires once it has both a pose and a rate sample: at most the first row unmatched
            assert d['samples_recorded'] - 1 <= d['compared'] <= d['samples_recorded'] and np.isfinite(d['rms_diff'])
        assert (tmp_path / ctl / 'replay_commands.png').stat().st_size > 10000
    a = json.loads((tmp_path / 'tau3' / 'replay.json').read_text())
    b = json.loads((tmp_path / 'tau1' / 'replay.json').read_text())
    assert a['joints'][C.JOINT_RUDDER]['rms_diff'] != b['joints'][C.JOINT_RUDDER]['rms_diff']


def test_runner_and_replay_bags_decode_independently(runner_bag, tmp_path):
    from test_decode_independent import check_bag
    run_replay(runner_bag, 'tau3', tmp_path / 'rep', mode='stack', task='a')
    for folder in (runner_bag, tmp_path / 'rep'):
        first = check_bag(folder)
        assert C.ACTUATOR_COMMAND.name in first
    assert replay_topic('tau3', C.ACTUATOR_COMMAND.name) in first
