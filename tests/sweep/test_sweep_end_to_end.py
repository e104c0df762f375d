"""`flap sweep` end to end with the real embedded runner (MuJoCo + aero + ControlStack + MCAP +
analyze_bag), on tiny runs: ok, diverged and failed runs recorded, resume, --only, keep-bags, and the
local pool and a 127.0.0.1 Dask LocalCluster giving identical rows."""
from __future__ import annotations

import math
import re

import pytest
import yaml

from flap_tools.sweep.cli import main
from flap_tools.sweep.driver import run_sweep
from flap_tools.sweep.executors import DaskExecutor, LocalPoolExecutor
from flap_tools.sweep.results import read_results
from flap_tools.sweep.spec import load_spec
from flap_msgs_py.bag import open_bag

SPEC = {'sweep': {
    'name': 'e2e', 'seed': 3,
    'base': {'inline': {'name': 'e2e', 'robot': 'default', 'duration': '0.2 s', 'task': 'a',
                        'attitude_controller': 'tau3', 'ground': {'enabled': True, 'end_on_contact': True},
                        'publish': {'aero_elements': '0 Hz', 'aero_markers': '0 Hz', 'clock': '0 Hz',
                                    'joint_states': '0 Hz', 'induced_velocity': '0 Hz', 'status': '0 Hz'}}},
    # tau_nonexistent: the ControlStack refuses it (failed); z = 0 starts on the ground (diverged).
    'parameters': {'attitude_controller': {'values': ['tau3', 'tau_nonexistent']},
                   'start.position[2]': {'values': [1.5, 0.0]}},
    'metrics': ['psi_max', 'psi_rms']}}
LAST = re.compile(r'^runs=(\d+) failed=(\d+) wall_s=(\d+\.\d+)$')


@pytest.fixture()
def spec_file(tmp_path):
    p = tmp_path / 'e2e.yaml'
    p.write_text(yaml.safe_dump(SPEC))
    return p


def last_line(capsys):
    out = capsys.readouterr().out.strip().splitlines()
    m = LAST.match(out[-1])
    assert m, out[-1]
    return int(m.group(1)), int(m.group(2)), out


def test_sweep_with_the_real_runner(spec_file, tmp_path, capsys):
    out = tmp_path / 'out'
    assert main([str(spec_file), '--out', str(out), '--workers', '2', '--limit', '2', '--no-progress',
                 '--keep-bags']) == 0
    assert last_line(capsys)[:2] == (2, 1)
    # Run 0 alone, in this process, reproduces its recorded row (right away: the configs it reads
    # are shared files of a working tree).
    assert main([str(spec_file), '--out', str(out), '--only', '0']) == 0
    runs, failed, text = last_line(capsys)
    assert (runs, failed) == (1, 0) and 'matches the recorded row' in text, [t for t in text if 'recorded' in t]
    assert main([str(spec_file), '--out', str(out), '--workers', '2', '--resume', '--no-progress',
                 '--keep-bags']) == 0
    runs, failed, text = last_line(capsys)
    assert (runs, failed) == (2, 2)  # only the two missing runs, both not ok
    assert any('best run: #0' in ln for ln in text)
    rows = {(r['attitude_controller'], r['start.position[2]']): r for r in read_results(out, load_spec(spec_file))}
    assert len(rows) == 4
    ok = rows[('tau3', 1.5)]
    assert ok['status'] == 'ok' and ok['end_reason'] == 'duration' and ok['sim_time_s'] == pytest.approx(0.2)
    assert 0.0 <= ok['psi_rms'] <= ok['psi_max'] <= 2.0 and ok['window_end_s'] > ok['window_start_s']
    bag = open_bag(ok['bag'])
    assert '/flap/actuators/command' in bag.topics() and '/flap/pose' in bag.topics()
    ground = rows[('tau3', 0.0)]
    assert ground['status'] == 'diverged' and 'ground_contact' in ground['reason']
    for z in (1.5, 0.0):
        bad = rows[('tau_nonexistent', z)]
        assert bad['status'] == 'failed' and 'tau_nonexistent' in bad['reason'] and math.isnan(bad['psi_max'])
    assert (out / 'summary.md').is_file()
    assert sorted(p.name for p in (out / 'plots').iterdir()) == sorted([
        'psi_max_vs_attitude_controller.png', 'psi_max_vs_start.position_2.png', 'heatmap_psi_max.png',
        'psi_rms_vs_attitude_controller.png', 'psi_rms_vs_start.position_2.png', 'heatmap_psi_rms.png',
        'ok_fraction_vs_attitude_controller.png', 'ok_fraction_vs_start.position_2.png'])


@pytest.mark.slow  # two pools of simulator processes; the Dask machinery itself is in test_sweep_machinery.py
def test_local_pool_and_dask_give_identical_rows(spec_file, tmp_path):
    spec = load_spec(spec_file)
    with LocalPoolExecutor(2) as ex:
        run_sweep(spec, tmp_path / 'pool', ex, progress=False)
    ex = DaskExecutor(None, workers=2)
    try:
        assert ex.address.startswith('tcp://127.0.0.1:')
        run_sweep(spec, tmp_path / 'dask', ex, progress=False)
    finally:
        ex.close()
    a, b = read_results(tmp_path / 'pool', spec), read_results(tmp_path / 'dask', spec)
    assert [r['index'] for r in a] == [r['index'] for r in b] == [0, 1, 2, 3]
    for ra, rb in zip(a, b):
        for k in ra:
            if k == 'wall_s':
                continue
            x, y = ra[k], rb[k]
            if k == 'reason':  # a failed run's reason may name the worker's temporary folder
                x, y = re.sub(r'/tmp/\S+', '', x), re.sub(r'/tmp/\S+', '', y)
            assert x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)), (k, x, y)
    assert a[0]['status'] == 'ok' and math.isfinite(a[0]['psi_max'])


@pytest.mark.slow  # a real sweep process, stopped part-way and resumed
def test_sigterm_keeps_finished_runs_and_resume_completes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    spec = {'sweep': {'name': 'stop', 'seed': 9,
                      'base': {'inline': {'name': 'stop', 'robot': 'default', 'duration': '0.2 s', 'task': 'a',
                                          'attitude_controller': 'tau3', 'ground': {'enabled': False}}},
                      'draws': 30,
                      'parameters': {'control.attitude_node.k_R': {'distribution': 'uniform', 'low': 1.0, 'high': 3.0}},
                      'metrics': ['psi_max']}}
    p = tmp_path / 'stop.yaml'
    p.write_text(yaml.safe_dump(spec))
    out = tmp_path / 'out'
    flap = Path(sys.executable).parent / 'flap'
    cmd = [str(flap)] if flap.exists() else [sys.executable, '-m', 'flap_tools.cli']
    proc = subprocess.Popen(cmd + ['sweep', str(p), '--out', str(out), '--workers', '2', '--no-progress'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        journal = out / 'results.jsonl'
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 2):
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    done = len(journal.read_text().splitlines())
    assert proc.returncode == 130 and 'continue with --resume' in stderr, (proc.returncode, stderr[-2000:])
    assert 2 <= done < 30
    rows = read_results(out, load_spec(p))
    assert len(rows) == done and all(r['status'] == 'ok' for r in rows)
    assert main([str(p), '--out', str(out), '--workers', '2', '--resume', '--no-progress', '--no-plots']) == 0
    assert len(read_results(out, load_spec(p))) == 30
