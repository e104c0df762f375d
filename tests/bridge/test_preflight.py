"""flap preflight as a real process over DDS: with nothing running every check is NO-GO (exit 1);
with a real bridge_node on a pty, a pose publisher, command publisher and a real filter_node it is
GO (exit 0); stopping the poses turns the mocap rows NO-GO; once armed, preflight says NO-GO on
the bridge state and flap calibrate refuses to run (exit 2)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
import yaml

from flap_msgs_py.config import config_path

from bridge_rig import Rig

pytestmark = pytest.mark.ros


def _config(tmp_path):
    """bridge.yaml with one control node (filter_node) and limits for a loaded 2-core test machine."""
    data = yaml.safe_load(config_path('bridge.yaml').read_text())
    b = data['bridge']
    b['preflight'].update(discovery_s=1.5, window_s=2.0, mocap_rate_min_hz=40.0, pose_max_age_s=0.5,
                          tx_rate_min_hz=25.0, command_rate_min_hz=25.0, control_nodes=['filter_node'])
    b['safety'].update(pose_timeout_s=0.5, command_timeout_s=0.5)
    p = tmp_path / 'bridge.yaml'
    p.write_text(yaml.safe_dump(data))
    return p


def _rows(out):
    """check name -> result column of the table."""
    rows = {}
    for line in out.splitlines():
        for word in (' NO-GO ', ' GO '):
            if word in f'{line} ':
                rows[line.split('  ')[0].strip()] = word.strip()
                break
    return rows


def _background(rig, *args):
    proc = subprocess.Popen([sys.executable, '-m', 'flap_tools.cli', *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    rig.spin_until(lambda: proc.poll() is not None, 60, f'flap {" ".join(args)}')
    return proc.returncode, proc.stdout.read()


def test_no_go_with_nothing_running(tmp_path):
    p = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'preflight', '--config', str(_config(tmp_path)),
                        '--mocap-topic', '/test/mocap/none'], capture_output=True, text=True, timeout=60)
    rows = _rows(p.stdout)
    assert p.returncode == 1, p.stdout + p.stderr
    assert rows['mocap rate'] == rows['bridge status'] == rows['control filter_node'] == 'NO-GO', p.stdout
    assert set(rows.values()) == {'NO-GO'} and p.stdout.splitlines()[-1].startswith('NO-GO')
    p = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'preflight', '--config', str(tmp_path / 'none.yaml')],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and 'not found' in p.stderr


def test_go_then_no_go_over_dds(tmp_path):
    cfg = _config(tmp_path)
    args = ('preflight', '--config', str(cfg), '--mocap-topic', '/test/mocap/pose')
    filt = subprocess.Popen([sys.executable, '-m', 'flap_control.nodes.filter_node'], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    r = Rig(tmp_path, extra_params=[f'config:={cfg}'])
    r.pose_stamp_ns = lambda k: time.time_ns()                   # mocap stamps: this machine's clock
    try:
        r.spin_until(lambda: len(r.port.snapshot()) > 20, 30, 'frames on the pty')
        for attempt in range(3):                                 # node start-up on a loaded machine
            rc, out = _background(r, *args)
            if rc == 0:
                break
        assert rc == 0 and out.splitlines()[-1] == 'GO', out
        rows = _rows(out)
        assert {'mocap rate', 'serial link', 'failsafe pulses', 'motor stop', 'geofence',
                'control filter_node'} <= set(rows), out
        r.pose_stamp_ns = lambda k: None                         # the mocap publisher goes quiet
        rc, out = _background(r, *args)
        rows = _rows(out)
        assert rc == 1 and rows['mocap rate'] == rows['pose in geofence'] == rows['ready to arm'] == 'NO-GO', out
        assert rows['serial link'] == rows['failsafe pulses'] == rows['control filter_node'] == 'GO', out
        r.pose_stamp_ns = lambda k: time.time_ns()
        r.arm_until_ok()
        rc, out = _background(r, *args)
        rows = _rows(out)
        assert rc == 1 and rows['bridge state'] == 'NO-GO' and rows['mocap rate'] == 'GO', out
        measured = tmp_path / 'm.txt'
        measured.write_text('1200 -0.4\n1500 0.0\n1800 0.4\n')
        rc, out = _background(r, 'calibrate', 'rudder', '--measured', str(measured), '--config', str(cfg),
                              '--out', str(tmp_path / 'cal.yaml'))
        assert rc == 2 and 'the bridge is armed' in out and not (tmp_path / 'cal.yaml').exists(), out
    finally:
        rc, out = r.close()
        os.killpg(filt.pid, signal.SIGINT)
        try:
            filt.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(filt.pid, signal.SIGKILL)
            filt.wait(timeout=5)
    assert rc == 0, out[-3000:]
