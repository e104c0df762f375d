"""Sim-to-real on the authors' real flight logs (../shared/reference/flight_logs, via the conftest's
reference_dir fixture: these tests skip with the reason when the reference data is absent).

- `flap predict` on a short slice of the tau3 flight gives finite figures and the JSON keys;
- the logged commands have a measurable effect in the model: the model's prediction differs from the
  zero-command-effect baseline's (the full-flight figures, where the fitted model does and does not
  beat that baseline, are in docs/sim_to_real.md with their commands);
- `flap identify flight` writes a robot.yaml (and bridge.yaml) the simulator loads and flies;
- corrupted logs (NaN rows, non-rotation R, a gap) give a clean report; an unusable one exits 2 with
  one line, no traceback.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flap_tools.identify import flight as identify_flight
from flap_tools.identify import predict

TAU3 = 'attitude_hold_tau3_2023-01-13_18-17-20.mat'
KEYS = ('rate_rmse_model', 'rate_rmse_constant', 'att_rmse_model', 'att_rmse_constant', 'n_windows')


@pytest.fixture(scope='module')
def tau3(reference_dir):
    return reference_dir / 'flight_logs' / TAU3


def test_predict_slice_gives_finite_figures_and_keys(tau3, tmp_path):
    out = tmp_path / 'p.json'
    rc = predict.main(['default', str(tau3), '--window', '23,23.8', '--json', str(out), '--plot',
                       str(tmp_path / 'p.png')])
    assert rc == 0
    res = json.loads(out.read_text())
    for k in KEYS:
        assert k in res
    assert res['n_windows'] >= 2
    for k in KEYS[:-1]:
        assert math.isfinite(res[k]) and res[k] >= 0.0
    assert [row['horizon_s'] for row in res['per_horizon']] == [0.1, 0.25, 0.5]
    # the commands act in the model: its body-rate prediction differs from the frozen-command baseline's
    row = res['per_horizon'][1]
    assert abs(row['rate_rmse_model'] - row['rate_rmse_zero_command']) > 1e-3
    assert (tmp_path / 'p.png').stat().st_size > 0


@pytest.mark.slow
def test_identify_writes_a_robot_the_simulator_flies(tau3, tmp_path):
    from flap_sim.robot import load_robot
    from flap_sim.simulator import Simulator
    import yaml
    from flap_msgs_py.config import config_path, read_yaml
    cfg = read_yaml(config_path('identify.yaml'))
    cfg['identify']['fit'].update(thrust_frequencies=[0.9, 1.1, 1.3], sensitivity_cycles=1, bootstrap=5,
                                  delays=[0.0, 0.04])                  # a cheap fit: the files, not the figures
    (tmp_path / 'identify.yaml').write_text(yaml.safe_dump(cfg))
    out = tmp_path / 'fit'
    rc = identify_flight.main([str(tau3), '--out', str(out), '--eval-windows', '2', '--strip-velocity',
                               'strip_point', '--no-closed-loop', '--config', str(tmp_path / 'identify.yaml')])
    assert rc == 0
    rep = json.loads((out / 'identify.json').read_text())
    for n, g in rep['channel_gain'].items():
        assert math.isfinite(g['value']) and math.isfinite(g['std']), n
    robot = load_robot(out / 'robot.yaml')
    sim = Simulator(robot=robot, scenario={'name': 't', 'robot': str(out / 'robot.yaml'), 'duration': 0.05,
                                           'ground': {'enabled': False}})
    sim.run(50)
    assert sim.success
    cmap, src = predict.load_channel_map(None, out / 'robot.yaml')
    assert src.endswith('bridge.yaml') and src != 'config/bridge.yaml'
    assert predict.stored_delays(out / 'robot.yaml').keys() == set(cmap.joints)


def _corrupt(src, dst, unusable=False):
    from scipy.io import loadmat, savemat
    raw = {k: v for k, v in loadmat(str(src)).items() if not k.startswith('__')}
    n = raw['record_time_stamp'].size
    t = raw['record_time_stamp'].ravel()
    if unusable:
        raw['record_p'] = np.full_like(raw['record_p'], np.nan)
    else:
        rows = np.nonzero((t - t[0] > 23.0) & (t - t[0] < 24.0))[0]
        raw['record_p'][rows[::7]] = np.nan                       # NaN rows
        R = raw['record_Flapper_att']
        R[rows[3::11]] *= 2.0                                      # not rotations
        keep = ~((t - t[0] > 23.3) & (t - t[0] < 23.6))            # a 0.3 s gap
        for k, v in raw.items():
            if v.shape[0] == n:
                raw[k] = v[keep]
            elif v.ndim == 2 and v.shape[1] == n:
                raw[k] = v[:, keep]
    savemat(str(dst), raw)


def test_corrupted_log_gives_a_clean_report(tau3, tmp_path, capsys):
    bad = tmp_path / 'bad_tau3.mat'
    _corrupt(tau3, bad)
    out = tmp_path / 'p.json'
    rc = predict.main(['default', str(bad), '--window', '22.8,24.4', '--json', str(out)])
    assert rc == 0
    res = json.loads(out.read_text())
    iss = res['data_issues']
    assert iss['non_finite_rows'] > 0 and iss['non_rotation_rows'] > 0
    assert any(g[1] >= 0.3 for g in iss['gaps'])
    assert all(math.isfinite(res[k]) for k in KEYS[:-1])
    unusable = tmp_path / 'nan_tau3.mat'
    _corrupt(tau3, unusable, unusable=True)
    capsys.readouterr()
    assert predict.main(['default', str(unusable)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'nothing to predict or fit' in err[0] and 'Traceback' not in err[0]
