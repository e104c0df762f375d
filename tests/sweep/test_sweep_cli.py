"""`flap sweep` command line: errors, --list; the runs themselves are in test_sweep_end_to_end.py."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import yaml

from flap_tools.sweep.cli import main

REPO = Path(__file__).resolve().parents[2]
GAIN = REPO / 'config' / 'sweeps' / 'gain_attitude_a.yaml'


def test_bad_spec_exits_2_naming_the_key(tmp_path, capsys):
    spec = yaml.safe_load(GAIN.read_text())
    spec['sweep']['parameters']['control.attitude_node.k_R'] = {'values': [1.0], 'distribution': 'uniform'}
    p = tmp_path / 'bad.yaml'
    p.write_text(yaml.safe_dump(spec))
    assert main([str(p), '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert "sweep.parameters.control.attitude_node.k_R" in err and 'Fix:' in err
    assert not (tmp_path / 'o').exists()


def test_list_prints_every_run(capsys):
    assert main([str(GAIN), '--list']) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith('gain_attitude_a: 25 runs (25 points x 1 draws)')
    assert len(out) == 26 and out[1].startswith('0\tseed=')
    assert 'control.attitude_node.k_R=0.25\tcontrol.attitude_node.k_Omega=0.025' in out[1]


def test_out_is_required(capsys):
    assert main([str(GAIN)]) == 2
    assert '--out DIR is required' in capsys.readouterr().err


def test_flap_sweep_console_entry():
    """The `flap` command dispatches `sweep` to this package."""
    flap = REPO / '.venv' / 'bin' / 'flap'
    cmd = [str(flap)] if flap.exists() else [sys.executable, '-m', 'flap_tools.cli']
    r = subprocess.run(cmd + ['sweep', str(GAIN), '--list', '--limit', '2'], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 3


def test_set_overrides_every_run(capsys):
    from flap_tools.sweep.spec import load_spec

    s = load_spec(GAIN, {'duration': 3.0, 'start.position[2]': 2.0})
    r = s.run(7)
    assert r.scenario['duration'] == 3.0 and r.scenario['start']['position'][2] == 2.0
    assert s.digest != load_spec(GAIN).digest
    assert main([str(GAIN), '--list', '--limit', '1', '--set', 'duration=3']) == 0
    assert main([str(GAIN), '--list', '--set', 'wind.bogus=1']) == 2
    assert "wind.bogus" in capsys.readouterr().err


def test_ray_executor_says_how_to_get_ray(tmp_path, capsys):
    try:
        import ray  # noqa: F401
    except ImportError:
        pass
    else:
        import pytest
        pytest.skip('ray is installed here: the message is for machines without it')
    assert main([str(GAIN), '--out', str(tmp_path / 'o'), '--executor', 'ray']) == 2
    err = capsys.readouterr().err
    assert 'cannot start the ray executor' in err and 'pip install' in err and '--executor dask' in err
    assert not (tmp_path / 'o').exists()


def test_unreachable_dask_address_fails_cleanly(tmp_path, capsys):
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    assert main([str(GAIN), '--out', str(tmp_path / 'o'), '--address', f'tcp://127.0.0.1:{port}',
                 '--connect-timeout-s', '2']) == 2
    assert 'cannot start the dask executor' in capsys.readouterr().err


def test_bench_prints_its_figures(capsys):
    """`flap bench sweep` runs (executor-only workload here; figures are printed, not asserted)."""
    from flap_tools.bench.sweep import main as bench

    assert bench(['--workload', 'cpu', '--cpu-ms', '20', '--runs', '4', '--repeat', '1', '--noop-tasks', '20']) == 0
    out = capsys.readouterr().out
    last = out.strip().splitlines()[-1]
    assert re.match(r'^bench_sweep: speedup_local_vs_serial=\d+\.\d+ dask_overhead_per_run_ms=-?\d+\.\d+ '
                    r'serial_runs_per_min=\d+\.\d+ local_runs_per_min=\d+\.\d+$', last), last
    assert 'LocalCluster at tcp://127.0.0.1:' in out
