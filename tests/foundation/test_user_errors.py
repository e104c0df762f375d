"""What a user sees when they get something wrong: the real commands, run as a user runs them.

A user error (a bad value in a config file, an unknown name, a bag or flight log of the wrong
shape, a closed pipe) ends with exit status 2 and one line on stderr that names the file, the key
and the value; never a traceback.
"""
from __future__ import annotations

import re
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest
import yaml

from flap_msgs_py.config import ConfigError, Field, config_path, validate

FLAP = [sys.executable, '-m', 'flap_tools']


def _run(args, cwd=None, timeout=240):
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _one_user_error(r, *names) -> str:
    """Exit 2, no traceback, exactly one line on stderr naming each of names; returns the line."""
    assert 'Traceback' not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1, r.stderr
    for n in names:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]


def _scenario(tmp_path, **keys) -> Path:
    sc = {'name': 'ux', 'duration': '0.02 s', **keys}
    path = tmp_path / 'ux_scenario.yaml'
    path.write_text(yaml.safe_dump({'scenario': sc}))
    return path


def test_negative_mass_in_a_robot_file_names_file_key_and_value(tmp_path):
    text = config_path('robot.yaml').read_text()
    bad = re.sub(r'mass: 0\.022 kg', 'mass: -0.022 kg', text, count=1)
    assert bad != text
    robot = tmp_path / 'negative_mass.yaml'
    robot.write_text(bad)
    sc = _scenario(tmp_path, robot=str(robot))
    r = _run(FLAP + ['run', str(sc), '--out', str(tmp_path / 'out'), '--no-progress'])
    _one_user_error(r, robot, 'mass', '-0.022', 'Fix')


def test_unknown_robot_in_a_scenario_suggests_the_close_name(tmp_path):
    sc = _scenario(tmp_path, robot='xwng')
    r = _run(FLAP + ['run', str(sc), '--out', str(tmp_path / 'out'), '--no-progress'])
    _one_user_error(r, sc, 'scenario.robot', 'xwng', "did you mean 'xwing'")


def test_unknown_scenario_and_unknown_key_get_did_you_mean(tmp_path):
    r = _run(FLAP + ['run', 'hovr', '--no-progress'], cwd=tmp_path)
    _one_user_error(r, 'hovr', "did you mean 'hover'")
    path = tmp_path / 'typo.yaml'
    path.write_text(yaml.safe_dump({'scenario': {'name': 'typo', 'durtion': 1.0}}))
    r = _run(FLAP + ['run', str(path), '--no-progress'], cwd=tmp_path)
    _one_user_error(r, path, 'durtion', "did you mean 'duration'")


def test_validate_names_the_close_key_and_choice():
    schema = {'mass_kg': Field(float, unit='kg'), 'mode': Field(str, choices=('lockstep', 'free'))}
    with pytest.raises(ConfigError, match=r"'mas_kg': unknown key \(did you mean 'mass_kg'\?\)"):
        validate({'mass_kg': 1.0, 'mode': 'free', 'mas_kg': 2.0}, schema, 'f.yaml')
    with pytest.raises(ConfigError, match=r"got 'lockstp' \(did you mean 'lockstep'\?\)"):
        validate({'mass_kg': 1.0, 'mode': 'lockstp'}, schema, 'f.yaml')
    with pytest.raises(ConfigError) as info:          # nothing close: no suggestion
        validate({'mass_kg': 1.0, 'mode': 'free', 'zzz': 0}, schema, 'f.yaml')
    assert 'did you mean' not in str(info.value)


@pytest.mark.parametrize('flag,value,close', [('--attitude-controller', 'tau9', 'tau3'),
                                              ('--trajectory-controller', 'u_t4', 'u_t1'),
                                              ('--task', 'v_circel', 'v_circle'),
                                              ('--gain-set', 'xwing_sm', 'xwing_sim')])
def test_unknown_controller_task_or_gain_set_on_the_command_line(tmp_path, flag, value, close):
    r = _run(FLAP + ['run', 'hover', flag, value, '--out', str(tmp_path / 'out'), '--no-progress'])
    _one_user_error(r, flag if flag != '--gain-set' else 'gain set', repr(value), repr(close))
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('key,value,close,valid', [('task', 'hovr', 'hover', "'v_circle'"),
                                                    ('attitude_controller', 'tau4', 'tau3', "['tau1', 'tau2', 'tau3']"),
                                                    ('trajectory_controller', 'u_t7', 'u_t3', "'u_t1'")])
def test_unknown_task_or_controller_in_a_scenario_names_the_scenario_file_and_key(tmp_path, key, value, close, valid):
    """Blamed on the scenario (not on tasks.yaml or control.yaml, which are right), before the model is built."""
    data = yaml.safe_load(config_path('hover', 'scenarios').read_text())
    data['scenario'][key] = value
    sc = tmp_path / 'misspelt.yaml'
    sc.write_text(yaml.safe_dump(data))
    r = _run(FLAP + ['run', str(sc), '--duration', '0.02', '--out', str(tmp_path / 'out'), '--no-progress'])
    line = _one_user_error(r, sc, f"'scenario.{key}'", repr(value), f"(did you mean {close!r}", valid)
    assert 'control.yaml' not in line and 'tasks.yaml' not in line
    assert not (tmp_path / 'out').exists()


def test_controller_flags_change_what_flies(tmp_path):
    out = tmp_path / 'tau1'
    r = _run(FLAP + ['run', 'hover', '--duration', '0.05', '--attitude-controller', 'tau1',
                     '--trajectory-controller', 'u_t2', '--gain-set', 'paper', '--out', str(out), '--no-progress'])
    assert r.returncode == 0, r.stderr
    assert 'attitude=tau1 trajectory=u_t2 gain_sets=paper/paper' in r.stdout
    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert 'attitude=tau1 trajectory=u_t2 gain_sets=paper/paper' in meta['custom_data']['controllers']
    # the scenario's own choice without the flags (config/scenarios/hover.yaml: tau3, u_t1)
    r = _run(FLAP + ['run', 'hover', '--duration', '0.02', '--out', str(tmp_path / 'own'), '--no-progress'])
    assert r.returncode == 0, r.stderr
    assert 'attitude=tau3 trajectory=u_t1' in r.stdout


def test_wind_flag_replaces_the_constant_wind_only():
    from flap_sim.scenario import load_scenario
    from flap_tools.runner import scenario_overrides
    sc = load_scenario('hover')
    windy = scenario_overrides(sc, wind=[0.5, -0.25, 0.0])
    assert windy.raw['wind']['constant'] == [0.5, -0.25, 0.0]
    assert windy.raw['wind']['gust'] == sc.raw['wind']['gust']
    r = _run(FLAP + ['run', 'hover', '--wind', '1,2', '--no-progress'])
    assert r.returncode == 2 and 'Traceback' not in r.stderr and "--wind '1,2'" in r.stderr


def test_task_on_an_open_loop_scenario_is_refused(tmp_path):
    r = _run(FLAP + ['run', 'hover_open_loop', '--task', 'hover', '--out', str(tmp_path / 'o'), '--no-progress'])
    _one_user_error(r, '--task', 'open loop', '--attitude-controller')


def _bag_with_pose_type(folder: Path, msg_class) -> Path:
    from flap_msgs_py.bag import BagWriter
    w = BagWriter(folder)
    for i in range(20):
        m = msg_class()
        m.header.stamp.nanosec = i * 10_000_000
        w.write('/flap/pose', m, i * 10_000_000)
    w.close()
    return folder


def test_analyze_a_bag_whose_pose_has_another_type(tmp_path):
    from geometry_msgs.msg import PointStamped
    bag = _bag_with_pose_type(tmp_path / 'wrong', PointStamped)
    r = _run(FLAP + ['analyze', str(bag), '--no-progress'])
    _one_user_error(r, 'wrong.mcap', '/flap/pose', 'geometry_msgs/msg/PointStamped', 'geometry_msgs/msg/PoseStamped')


def test_analyze_reports_its_stages_on_stderr(tmp_path):
    from geometry_msgs.msg import PoseStamped
    bag = _bag_with_pose_type(tmp_path / 'poses', PoseStamped)
    r = _run(FLAP + ['analyze', str(bag), '--no-plots'])
    assert r.returncode == 0, r.stderr
    stages = [ln for ln in r.stderr.splitlines() if ln.startswith('flap analyze: [')]
    assert any('reading' in s for s in stages) and any('metrics' in s for s in stages), r.stderr
    quiet = _run(FLAP + ['analyze', str(bag), '--no-plots', '--no-progress'])
    assert quiet.returncode == 0 and 'flap analyze: [' not in quiet.stderr


def test_import_a_mat_with_a_text_field(tmp_path):
    from scipy.io import savemat

    from flap_tools.flight_import import REQUIRED_FIELDS
    n = 5
    m = {f: np.zeros((n, 3)) for f in REQUIRED_FIELDS}
    m['record_time_stamp'] = np.arange(n) * 0.02
    m['record_Flapper_att'] = m['record_R_d'] = np.tile(np.eye(3), (n, 1, 1))
    m['record_Output_channel_data'] = np.full((n, 4), 1500.0)
    m['record_Observer_v'] = np.array(['fast'] * n)
    mat = tmp_path / 'text_field.mat'
    savemat(mat, m)
    r = _run(FLAP + ['import', str(mat), '--out', str(tmp_path / 'o')])
    _one_user_error(r, mat, 'record_Observer_v', 'fast', 'Fix')


def test_encode_refuses_an_infinite_pulse_width():
    r = _run([sys.executable, '-m', 'flap_bridge.encode', '--protocol', 'sbus', '--us', '1500,inf'])
    assert r.returncode == 2 and 'Traceback' not in r.stderr
    errors = [ln for ln in r.stderr.splitlines() if 'error:' in ln]
    assert len(errors) == 1 and "inf in '1500,inf' is not a finite number" in errors[0]


def test_bag_info_into_a_closed_pipe_is_quiet(tmp_path):
    from geometry_msgs.msg import PoseStamped
    bag = _bag_with_pose_type(tmp_path / 'piped', PoseStamped)
    p = subprocess.Popen(FLAP + ['bag', 'info', str(bag)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()                        # `| head` that has already exited
    err = p.stderr.read().decode()
    rc = p.wait(timeout=120)
    p.stderr.close()
    assert 'Traceback' not in err and 'BrokenPipe' not in err, err
    assert rc == 141


def test_version_names_the_package_and_the_commit():
    r = _run(FLAP + ['--version'])
    assert r.returncode == 0
    assert r.stdout.startswith(f"flap {version('flap-tools')}")
    root = Path(__file__).resolve().parents[2]
    head = subprocess.run(['git', '-C', str(root), 'rev-parse', '--short=12', 'HEAD'], capture_output=True, text=True)
    if head.returncode == 0:
        assert f'commit {head.stdout.strip()}' in r.stdout


def test_bench_help_lists_every_benchmark():
    from flap_tools.cli import BENCHES
    r = _run(FLAP + ['bench', '--help'])
    assert r.returncode == 0
    for name in BENCHES:
        line = [ln for ln in r.stdout.splitlines() if ln.strip().startswith(name + ' ')]
        assert len(line) == 1 and len(line[0].split()) > 2, (name, r.stdout)


def test_bench_sim_robots_with_a_bad_count_names_the_option_and_value():
    r = _run(FLAP + ['bench', 'sim', '--robots', '1,four'])
    _one_user_error(r, '--robots', '1,four', 'Fix')
