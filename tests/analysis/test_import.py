"""`flap import`: the authors' .mat flight logs -> bag folders that keep every sample and stamp."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.io import loadmat

from flap_bridge.channel_map import ChannelMap
from flap_tools.flight_import import FlightLogError, airborne_segments, load_flight_mat
from flap_tools.analysis.metrics import analyze_bag
from flap_msgs_py import contract as C
from flap_msgs_py.bag import open_bag
from flap_msgs_py.conversions import quaternion_msg_to_rot, stamp_to_ns

IMPORTED_TOPICS = (C.POSE.name, C.IMU.name, C.SETPOINT_POSITION.name, C.SETPOINT_ATTITUDE.name,
                   C.ACTUATOR_COMMAND.name, C.ODOM.name, C.ESO_DISTURBANCE.name, C.THRUST_COMMAND.name)


def test_import_keeps_sample_counts_stamps_and_values(imported_tau3, flight_logs):
    mat = loadmat(str([p for p in flight_logs if 'tau3' in p.name][0]))
    t = mat['record_time_stamp'].ravel()
    n = t.size
    reader = open_bag(imported_tau3)
    counts = reader.count()
    for topic in IMPORTED_TOPICS:
        assert counts[topic] == n, topic
    want_ns = np.round(t * 1e9).astype(np.int64)
    cmap = ChannelMap.from_config()
    got_t, got_stamp, got_p, got_R, got_cmd = [], [], [], [], []
    for topic, t_ns, msg in reader.messages([C.POSE.name, C.ACTUATOR_COMMAND.name]):
        if topic == C.POSE.name:
            got_t.append(t_ns)
            got_stamp.append(stamp_to_ns(msg.header.stamp))
            got_p.append([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])
            got_R.append(quaternion_msg_to_rot(msg.pose.orientation))
        else:
            got_cmd.append(dict(zip(msg.name, msg.position)))
    assert np.array_equal(np.sort(got_t), want_ns)
    assert np.array_equal(np.sort(got_stamp), want_ns)
    assert np.allclose(got_p, mat['record_p'][:, :, 0], atol=1e-12)
    # rotations: equal to the log wherever the log's matrix is a rotation
    R_log = mat['record_Flapper_att']
    dev = np.linalg.norm(np.einsum('nji,njk->nik', R_log, R_log) - np.eye(3), axis=(1, 2))
    ok = dev < 1e-2          # the log's matrices are orthonormal to ~0.4 % (median)
    assert ok.sum() > 0.6 * n
    assert np.allclose(np.array(got_R)[ok], R_log[ok], atol=1e-2)
    assert np.allclose([np.linalg.det(r) for r in got_R], 1.0, atol=1e-9)
    # commands: the PWM channels back through the bridge's channel map
    pwm = mat['record_Output_channel_data']
    for i in (0, n // 2, n - 1):
        for joint, spec in cmap.specs.items():
            us = spec.neutral_us + spec.sign * spec.us_per_unit * got_cmd[i][joint]
            assert us == pytest.approx(pwm[i, spec.channel], abs=1e-6), (i, joint)
    rep = json.loads((imported_tau3 / 'import_report.json').read_text())
    assert rep['samples'] == n and rep['controller'] == 'tau3'
    assert rep['topic_counts'][C.POSE.name] == n


def test_airborne_segments_rule():
    t = np.arange(0, 10, 0.01)
    z = np.where((t > 1) & (t < 6), 1.2, 0.05)
    z[300] = 0.1                                   # one low sample is bridged (merge gap)
    motor = t < 5.0
    segs = airborne_segments(t, z, motor, {'min_altitude_m': 0.3, 'merge_gap_s': 0.2, 'min_duration_s': 2.0})
    assert len(segs) == 1
    assert segs[0][0] == pytest.approx(1.01) and segs[0][1] == pytest.approx(4.99)
    assert airborne_segments(t, z, motor, {'min_altitude_m': 0.3, 'merge_gap_s': 0.2, 'min_duration_s': 5.0}) == []


def test_bad_mat_files_give_clear_errors(tmp_path, flight_logs):
    bad = tmp_path / 'bad.mat'
    bad.write_bytes(b'not a mat file at all')
    with pytest.raises(FlightLogError, match='not a MATLAB .mat file'):
        load_flight_mat(bad)
    from scipy.io import savemat
    m = loadmat(str(flight_logs[0]))
    del m['record_p']
    savemat(tmp_path / 'missing.mat', {k: v for k, v in m.items() if not k.startswith('__')})
    with pytest.raises(FlightLogError, match="missing field.*record_p"):
        load_flight_mat(tmp_path / 'missing.mat')
    r = subprocess.run([sys.executable, '-m', 'flap_tools', 'import', str(bad), '--out', str(tmp_path / 'o')],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'not a MATLAB .mat file' in r.stderr


@pytest.mark.slow
def test_all_three_flights_import_and_analyse(flight_logs, tmp_path):
    for log in flight_logs:
        out = tmp_path / log.stem
        r = subprocess.run([sys.executable, '-m', 'flap_tools', 'import', str(log), '--out', str(out)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert 'airborne segments' in r.stdout
        m = analyze_bag(out)
        assert m['task'] == 'attitude'
        assert m['airborne_segments_s'], log.name
        a, b = m['window_s']
        seg = max(m['airborne_segments_s'], key=lambda s: s[1] - s[0])
        assert seg[0] <= a < b <= seg[1]
        for k in ('psi_max', 'psi_rms', 'pos_err_max', 'pos_err_rms'):
            assert m[k] is not None and np.isfinite(m[k])
        assert 0.0 < m['psi_rms'] <= m['psi_max'] <= 2.0
