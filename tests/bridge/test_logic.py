"""Channel map, safety state machine and mocap processing: pure logic, no ROS, no serial."""
from __future__ import annotations

import math

import pytest
import yaml

from flap_msgs_py.config import ConfigError
from flap_msgs_py.contract import ACTUATOR_JOINTS
from flap_bridge.channel_map import ChannelMap
from flap_bridge.config import load_bridge_config
from flap_bridge.safety import Safety, SafetyConfig, State


@pytest.fixture
def cmap():
    return ChannelMap.from_config()


def test_default_map_is_the_authors(cmap):
    s = cmap.specs
    assert (s['rudder'].channel, s['wing_bias_left'].channel, s['flap_frequency'].channel,
            s['wing_bias_right'].channel) == (0, 1, 2, 3)
    assert set(cmap.joints) == set(ACTUATOR_JOINTS)
    fs = cmap.failsafe_us()
    assert fs[2] == 2100.0                      # motor stop
    assert fs[0] == fs[1] == fs[3] == 1500.0    # servos neutral
    # inverted motor: more frequency -> shorter pulse; full throttle is 900 us
    f = s['flap_frequency']
    assert cmap.to_us({'flap_frequency': f.value_max})[2] < cmap.to_us({'flap_frequency': f.value_min})[2] < 2100.0
    assert cmap.to_us({'flap_frequency': 1e3})[2] >= 900.0


def test_limits_and_round_trip(cmap):
    f = cmap.specs['flap_frequency']
    vals = {'rudder': 0.3, 'wing_bias_left': -0.5, 'wing_bias_right': 0.2,
            'flap_frequency': 0.5 * (f.value_min + f.value_max)}
    back = cmap.from_us(cmap.to_us(vals))
    for k, v in vals.items():
        assert back[k] == pytest.approx(v, abs=1e-9)
    us = cmap.to_us({'rudder': 10.0, 'wing_bias_left': -10.0})
    assert 900.0 <= min(us) and max(us) <= 2100.0
    assert cmap.from_us(us)['rudder'] == pytest.approx(math.pi / 4, abs=1e-6)   # limited to the joint range


def test_frequency_band_comes_from_the_robot(cmap, repo_root):
    from flap_control.robot_params import load_robot_params
    rp = load_robot_params('default')
    s = cmap.specs['flap_frequency']
    assert (s.value_min, s.value_max) == (rp.f_min_hz, rp.f_max_hz)
    # inside the band: linear; outside it (below, negative, above) the motor stop, never a throttle
    assert cmap.to_us({'flap_frequency': rp.f_min_hz})[2] == pytest.approx(2100 - 50 * rp.f_min_hz)
    for f in (0.0, -5.0, -1e9, rp.f_min_hz - 0.01, rp.f_max_hz + 0.01, 1e9):
        assert cmap.to_us({'flap_frequency': f})[2] == 2100.0, f
    data = yaml.safe_load((repo_root / 'config' / 'bridge.yaml').read_text())['bridge']['channels']
    data['band_from_robot'] = ''
    data['joints']['flap_frequency']['value_min'] = 5.0
    from flap_bridge.config import SCHEMA
    from flap_msgs_py.config import validate
    own = ChannelMap.from_dict(validate(data, SCHEMA['channels'], 'test', 'channels'))
    assert own.specs['flap_frequency'].value_min == 5.0


def test_missing_or_nan_joint_falls_back(cmap):
    us = cmap.to_us({'rudder': float('nan')})
    assert us[0] == 1500.0 and us[2] == 2100.0
    us = cmap.to_us({}, fallback={'rudder': 0.1})
    assert us[0] == pytest.approx(1500 + 76.39437)


def test_bad_channel_map_names_key_and_fix(tmp_path, repo_root):
    data = yaml.safe_load((repo_root / 'config' / 'bridge.yaml').read_text())
    data['bridge']['channels']['joints']['rudder']['channel'] = 1
    p = tmp_path / 'bridge.yaml'
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match='both use channel 1'):
        ChannelMap.from_config(p)
    data['bridge']['channels']['joints']['rudder']['channel'] = 'zero'
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"channels.joints.rudder.channel.*Fix"):
        load_bridge_config(p)


JOINTS = ('rudder', 'flap_frequency')


def _safety():
    return Safety(SafetyConfig(0.2, 0.1, (-1.0, -1.0, 0.0), (1.0, 1.0, 2.0), 1e3), joints=JOINTS)


def _cmd(s, t, joints=JOINTS):
    """Commands for joints stamped and arriving at t (both clocks)."""
    return s.on_command(t, joints, t, wall_s=t)


def _pose(s, t, p=(0, 0, 1), finite=True, stamp=None):
    return s.on_pose(t, p, finite, stamp_s=t if stamp is None else stamp, wall_s=t)


def test_safety_starts_disarmed_and_arms_only_when_fresh():
    s = _safety()
    assert s.state == State.DISARMED and not s.output(0.0, 0.0)
    ok, why = s.arm(0.0, 0.0)
    assert not ok and 'command' in why
    _cmd(s, 1.0, ('rudder',))
    _pose(s, 1.0)
    ok, why = s.arm(1.05, 1.05)
    assert not ok and "'flap_frequency'" in why          # every joint must be fresh, not just one
    _cmd(s, 1.0)
    assert s.arm(1.05, 1.05)[0] and s.output(1.05, 1.05)


@pytest.mark.parametrize('scenario', ['command_stale', 'pose_stale', 'nan_pose', 'geofence', 'fault', 'disarm',
                                      'one_joint_stale', 'frozen_pose_stamp', 'backwards_pose_stamp',
                                      'frozen_command_stamp', 'wall_stale', 'clock_backwards'])
def test_safety_failsafe_scenarios_latch(scenario):
    s = _safety()
    _cmd(s, 0.0)
    _pose(s, 0.0)
    assert s.arm(0.0, 0.0)[0]
    t, wall = 0.05, 0.05
    if scenario == 'command_stale':
        _pose(s, 0.25)
        t = wall = 0.25
    elif scenario == 'pose_stale':
        _cmd(s, 0.15)
        t = wall = 0.15
    elif scenario == 'nan_pose':
        _pose(s, 0.05, (float('nan'), 0, 1), finite=False)
    elif scenario == 'geofence':
        _pose(s, 0.05, (0, 1.2, 1))
    elif scenario == 'fault':
        s.on_fault(0.05, 'serial write error')
    elif scenario == 'disarm':
        s.disarm(0.05)
    elif scenario == 'one_joint_stale':               # rudder keeps coming, flap_frequency does not
        for k in range(1, 26):
            _cmd(s, 0.01 * k, ('rudder',))
            _pose(s, 0.01 * k)
        t = wall = 0.25
    elif scenario in ('frozen_pose_stamp', 'backwards_pose_stamp'):
        for k in range(1, 16):                        # frames keep arriving, their stamps do not advance
            stamp = 0.0 if scenario == 'frozen_pose_stamp' else -0.01 * k
            assert not _pose(s, 0.01 * k, stamp=stamp)
            _cmd(s, 0.01 * k)
        t = wall = 0.15
    elif scenario == 'frozen_command_stamp':
        for k in range(1, 26):
            assert s.on_command(0.01 * k, JOINTS, 0.0, wall_s=0.01 * k) == list(JOINTS)   # not used
            _pose(s, 0.01 * k)
        t = wall = 0.25
    elif scenario == 'wall_stale':                    # the safety (sim) clock stands still, wall time runs
        wall = 0.25
        t = 0.0
    else:                                             # the safety clock jumps back 5 s
        assert s.output(0.05, 0.05)
        _cmd(s, 0.05)
        _pose(s, 0.05)
        t = -4.95
    assert not s.output(t, wall)
    assert s.state == (State.DISARMED if scenario == 'disarm' else State.FAILSAFE), s.reason
    # inputs coming back do not clear the latch
    t2 = max(t, wall) + 0.01
    _cmd(s, t2)
    _pose(s, t2)
    assert not s.output(t2, t2)
    assert s.arm(t2, t2)[0] and s.output(t2, t2)


def test_backwards_stamp_rebaselines_only_while_not_armed():
    """A restarted source (stamps reset to 0) can be armed on again once disarmed, not while armed."""
    s = _safety()
    _cmd(s, 10.0)
    _pose(s, 10.0)
    assert not _pose(s, 10.01, stamp=0.0)             # older stamp: new baseline, not fresh
    assert _pose(s, 10.02, stamp=0.01)                # the restarted stream is fresh again
    _cmd(s, 10.02)
    assert s.arm(10.02, 10.02)[0]
    assert not _pose(s, 10.03, stamp=0.0)
    assert not _pose(s, 10.04, stamp=0.005)           # armed: must pass the newest stamp (0.01)
    assert not s.output(10.2, 10.2) and 'stale mocap pose' in s.reason


def test_rearm_refused_outside_geofence():
    s = _safety()
    _cmd(s, 0.0)
    _pose(s, 0.0, (0, 0, 2.5))
    ok, why = s.arm(0.0, 0.0)
    assert not ok and 'geofence' in why


def test_safety_runs_on_the_core_clock_and_wall_time(bridge_cfg):
    """Under use_sim_time the node gives BridgeCore the ROS clock: inputs must be fresh in that time
    AND in wall time (a stopped sim clock cannot hide a stream that stopped)."""
    import time

    import numpy as np

    from flap_bridge.core import BridgeCore
    t = [100.0]
    cmd = {'rudder': 0.2, 'wing_bias_left': 0.0, 'wing_bias_right': 0.0, 'flap_frequency': 15.0}
    core = BridgeCore(bridge_cfg, clock=lambda: t[0])
    core.on_command(cmd, 100.0)
    core.on_mocap(100_000_000_000, [0, 0, 1.5], np.eye(3))
    assert core.arm()[0]
    assert core.pulses()[0] == pytest.approx(1500 + 0.2 * 763.9437)
    t[0] += core.cfg['safety']['pose_timeout_s'] + 0.01        # safety clock past the pose timeout
    assert core.pulses() == core.channel_map.failsafe_us()
    assert core.safety.state == State.FAILSAFE and 'pose' in core.safety.reason
    core.on_command(cmd, 101.0)
    core.on_mocap(101_000_000_000, [0, 0, 1.5], np.eye(3))
    assert core.arm()[0]
    time.sleep(core.cfg['safety']['command_timeout_s'] + 0.05)   # wall time passes, the clock does not
    assert core.pulses() == core.channel_map.failsafe_us()
    assert core.safety.state == State.FAILSAFE


def test_tx_loop_survives_an_exception(tmp_path):
    import os
    import time

    from flap_bridge.protocols import get_protocol
    from flap_bridge.serial_tx import SerialTx
    master, slave = os.openpty()
    calls = {'n': 0}
    faults = []

    def frame(_now):
        calls['n'] += 1
        if calls['n'] == 3:
            raise RuntimeError('boom')
        return b'\x55' * 27

    tx = SerialTx(os.ttyname(slave), get_protocol('multiprotocol'), 100.0, frame, 0.05, 0.07,
                  on_fault=lambda t, r: faults.append(r)).start()
    try:
        time.sleep(0.4)
    finally:
        tx.stop()
        os.close(master)
        os.close(slave)
    assert faults and 'boom' in faults[0]
    assert calls['n'] > 20 and tx.reconnects >= 1 and tx.tx.count > 10


def test_realtime_priority_covers_threads_started_later():
    """serial.realtime_priority: every thread of the process is SCHED_FIFO, and so are the threads it
    starts afterwards (TX, executor); without the privilege nothing changes and the reason is returned.
    Run in a child process: this one's scheduling stays as it is."""
    import subprocess
    import sys
    code = ('import os, threading\n'
            'from flap_msgs_py.realtime import apply_realtime_priority as rt\n'
            'print(rt(0))\n'
            'print(rt(1))\n'
            'out = []\n'
            't = threading.Thread(target=lambda: out.append(os.sched_getscheduler(0) == os.SCHED_FIFO))\n'
            't.start(); t.join()\n'
            'print(out[0], os.sched_getscheduler(0) == os.SCHED_FIFO)\n')
    lines = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=30,
                           check=True).stdout.split('\n')
    assert lines[0] == 'off'
    if lines[1].startswith('SCHED_FIFO 1 ('):
        assert lines[2] == 'True True'              # a thread started later inherits the policy
    else:
        assert lines[1].startswith('not permitted'), lines[1]
        assert lines[2] == 'False False'
