"""flap calibrate: the least-squares fit (slope, center, sign, residual), its refusals, the config
copy (only the three keys change, comments kept, the source untouched unless --write), and the
stepping of a channel on a pseudo-terminal with the answers on stdin."""
from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from flap_bridge.calibrate import (CalibrationError, Fit, bridge_problem, check_steps, fit_channel,
                                   set_joint_values, write_config)
from flap_bridge.channel_map import ChannelMap
from flap_bridge.config import load_bridge_config
from flap_bridge.protocols import get_protocol
from flap_msgs_py.config import ConfigError, config_path

from bridge_pty import PtyPort


def flap(*args, stdin='', timeout_s=60):
    p = subprocess.run([sys.executable, '-m', 'flap_tools.cli', *args], input=stdin, capture_output=True,
                       text=True, timeout=timeout_s)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture
def cmap(bridge_cfg):
    return ChannelMap.from_dict(bridge_cfg['channels'])


def test_fit_recovers_servo_and_motor(bridge_cfg, cmap):
    cal = bridge_cfg['calibrate']
    rng = np.random.default_rng(3)
    us = np.array(cal['servo_steps_us'])
    angle = (us - 1490.0) / 700.0 + rng.normal(0.0, 0.002, us.size)        # 700 us/rad around 1490 us
    fit = fit_channel(us, angle, cmap.specs['rudder'], cal)
    assert fit.us_per_unit == pytest.approx(700.0, rel=0.02) and fit.neutral_us == pytest.approx(1490.0, abs=3.0)
    assert not fit.inverted and 0.0 < fit.residual_rms < 0.005 and fit.points == us.size
    assert fit.residual_rms_us == pytest.approx(fit.residual_rms * fit.us_per_unit)
    us = np.array(cal['motor_steps_us'])
    f = (2050.0 - us) / 40.0                                                # inverted, 40 us/Hz, 0 Hz at 2050 us
    fit = fit_channel(us, f, cmap.specs['flap_frequency'], cal)
    assert fit.inverted and fit.us_per_unit == pytest.approx(40.0) and fit.neutral_us == pytest.approx(2050.0)
    assert fit.residual_rms == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('joint, values, why', [
    ('rudder', [0.1, 0.1, 0.1, 0.1, 0.1], 'does not change'),               # frozen reading
    ('rudder', [-0.4, -0.2, math.nan, 0.2, 0.4], 'not finite'),
    ('rudder', [-0.4, 0.4, -0.4, 0.4, -0.4], 'not lie on a line'),
    ('rudder', [-22.0, -11.0, 0.0, 11.0, 22.0], 'degrees given as radians'),
    ('rudder', [-0.01, -0.005, 0.0, 0.005, 0.01], 'plausible'),              # 30000 us/rad
    ('flap_frequency', [8.0, 10.0, -1.0, 14.0, 16.0], 'negative'),
])
def test_absurd_measurements_refused(bridge_cfg, cmap, joint, values, why):
    cal = bridge_cfg['calibrate']
    steps = cal['motor_steps_us' if joint == 'flap_frequency' else 'servo_steps_us']
    with pytest.raises(CalibrationError, match=why):
        fit_channel(steps, values, cmap.specs[joint], cal)


def test_too_few_points_refused(bridge_cfg, cmap):
    with pytest.raises(CalibrationError, match='distinct pulses'):
        fit_channel([1400.0, 1400.0, 1600.0], [-0.1, -0.1, 0.1], cmap.specs['rudder'], bridge_cfg['calibrate'])


def test_config_copy_changes_only_the_fitted_keys(tmp_path):
    src = config_path('bridge.yaml')
    text = src.read_text()
    out = set_joint_values(text, 'wing_bias_left', {'neutral_us': '1510.5', 'us_per_unit': '700.0000',
                                                     'inverted': 'true'})
    changed = [(a, b) for a, b in zip(text.splitlines(), out.splitlines()) if a != b]
    assert len(text.splitlines()) == len(out.splitlines()) and len(changed) == 3, changed
    assert all('#' not in a or '#' in b for a, b in changed)                 # trailing comments kept
    j = yaml.safe_load(out)['bridge']['channels']['joints']
    assert j['wing_bias_left'] == {**yaml.safe_load(text)['bridge']['channels']['joints']['wing_bias_left'],
                                   'neutral_us': 1510.5, 'us_per_unit': 700.0, 'inverted': True}
    assert j['wing_bias_right'] == yaml.safe_load(text)['bridge']['channels']['joints']['wing_bias_right']
    with pytest.raises(ConfigError, match='no bridge.channels.joints.elevator'):
        set_joint_values(text, 'elevator', {'neutral_us': '1500'})


def test_a_fit_the_bridge_would_refuse_is_not_written(tmp_path):
    src = config_path('bridge.yaml')
    out = tmp_path / 'b.yaml'
    # the motor's 0 Hz pulse beyond max_us: the stop could not be sent (check_safe)
    with pytest.raises(ConfigError, match='refuses'):
        write_config(src, out, 'flap_frequency', Fit(40.0, 2200.0, True, 0.0, 0.0, 5))
    assert not out.exists() and not list(tmp_path.iterdir())
    write_config(src, out, 'flap_frequency', Fit(40.0, 2050.0, True, 0.0, 0.0, 5))
    m = load_bridge_config(out)['channels']['joints']['flap_frequency']
    assert (m['us_per_unit'], m['neutral_us'], m['failsafe_us']) == (40.0, 2050.0, 2100.0)


def test_motor_steps_and_bridge_guards(bridge_cfg, cmap):
    cal = dict(bridge_cfg['calibrate'])
    m = cmap.specs['flap_frequency']
    check_steps(m, cal['motor_steps_us'], cal)
    cal['motor_limit_us'] = max(cal['motor_steps_us'])            # every step but one is more throttle
    with pytest.raises(CalibrationError, match='motor_limit_us'):
        check_steps(m, cal['motor_steps_us'], cal)
    assert bridge_problem(None, '/dev/ttyUSB0') is None
    assert 'stop bridge_node' in bridge_problem({'state': 'unknown'}, '/dev/ttyUSB0')
    assert 'armed' in bridge_problem({'state': 'armed', 'port': '/dev/ttyX'}, '/dev/ttyUSB0')
    assert 'holds' in bridge_problem({'state': 'disarmed', 'port': '/dev/ttyUSB0'}, '/dev/ttyUSB0')
    assert bridge_problem({'state': 'disarmed', 'port': '/dev/ttyX'}, '/dev/ttyUSB0') is None


@pytest.mark.ros
def test_cli_measured_file(tmp_path):
    src = config_path('bridge.yaml')
    before = src.read_text()
    good = tmp_path / 'rudder.txt'
    good.write_text('# pulse_us angle_deg\n1200 -24.1\n1350, -12.0\n1500 0.2\n1650 12.1\n1800 24.0\n')
    out = tmp_path / 'cal.yaml'
    rc, so, se = flap('calibrate', 'rudder', '--measured', str(good), '--deg', '--out', str(out))
    assert rc == 0, se
    r = load_bridge_config(out)['channels']['joints']['rudder']
    assert r['us_per_unit'] == pytest.approx(300.0 / math.radians(24.05), rel=0.01) and not r['inverted']
    assert 'RMS residual' in so and src.read_text() == before
    frozen = tmp_path / 'frozen.txt'
    frozen.write_text('1200 3\n1350 3\n1500 3\n1650 3\n1800 3\n')
    rc, so, se = flap('calibrate', '0', '--measured', str(frozen), '--deg', '--out', str(tmp_path / 'x.yaml'))
    assert rc == 2 and len(se.strip().splitlines()) == 1 and 'does not change' in se, se
    assert not (tmp_path / 'x.yaml').exists()
    rc, so, se = flap('calibrate', 'flap_frequency', '--measured', str(good))
    assert rc == 2 and '--motor' in se
    rc, so, se = flap('calibrate', 'rudder', '--measured', str(good), '--deg', '--config', str(out), '--out', str(out))
    assert rc == 2 and 'source config' in se
    rc, so, se = flap('calibrate', 'wing_bias_left', '--measured', str(good), '--deg', '--config', str(out), '--write')
    assert rc == 0, se
    j = load_bridge_config(out)['channels']['joints']
    assert j['wing_bias_left']['us_per_unit'] == pytest.approx(r['us_per_unit']) and j['rudder'] == r


@pytest.mark.ros
def test_cli_steps_a_servo_on_the_port(tmp_path):
    data = yaml.safe_load(config_path('bridge.yaml').read_text())
    data['bridge']['calibrate']['settle_s'] = 0.3
    cfg_path = tmp_path / 'bridge.yaml'
    cfg_path.write_text(yaml.safe_dump(data))
    cfg = load_bridge_config(cfg_path)
    proto = get_protocol('multiprotocol')
    port = PtyPort(str(tmp_path / 'ttyCAL'), proto)
    try:
        steps = cfg['calibrate']['servo_steps_us']
        answers = ''.join(f'{(us - 1500.0) / 12.0:.3f}\n' for us in steps)   # degrees: 687.5 us/rad
        t0 = time.monotonic()
        rc, so, se = flap('calibrate', 'rudder', '--deg', '--config', str(cfg_path), '--port', port.link,
                          '--out', str(tmp_path / 'cal.yaml'), stdin=answers)
        assert rc == 0, se
        frames = [v for t, v in port.snapshot() if t > t0]
    finally:
        port.close()
    cmap = ChannelMap.from_dict(cfg['channels'])
    fs = [proto.us_to_value(u) for u in cmap.failsafe_us()]
    ch = cmap.specs['rudder'].channel
    seen = []
    for v in frames:
        assert v[:ch] + v[ch + 1:] == fs[:ch] + fs[ch + 1:]              # every other channel at failsafe
        if not seen or seen[-1] != v[ch]:
            seen.append(v[ch])
    want = [proto.us_to_value(us) for us in steps]
    if seen[0] == fs[ch] and want[0] != fs[ch]:
        seen = seen[1:]                                                 # frames before the first step
    assert seen == want + [fs[ch]] and frames[-1] == fs, (seen, want)  # each step in turn, then failsafe
    r = load_bridge_config(tmp_path / 'cal.yaml')['channels']['joints']['rudder']
    assert r['us_per_unit'] == pytest.approx(12.0 * 180.0 / math.pi, rel=0.01)
