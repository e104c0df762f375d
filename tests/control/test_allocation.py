"""Per-robot allocation from the robot config (flap_control.allocation): the X-wing's mapping as
before, the hummingbird's signs in the simulator, config errors, and the hummingbird hovering."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from flap_control.allocation import load_allocation
from flap_control.params import load_all
from flap_msgs_py.config import ConfigError


def _clip(x, lim):
    return lim if x > lim else (-lim if x < -lim else x)


def _xwing_formula(tau, k_pitch, k_yaw, k_roll=-0.5, pitch_limit=0.7, yaw_limit=0.3, roll_limit=0.8,
                   rudder_limit=math.pi / 4, bias_limit=math.pi / 4):
    """The X-wing allocation as the project wrote it before it moved into the robot config
    (docs/model.md 4.7): pitch - yaw / pitch + yaw biases, rudder from roll."""
    pitch = _clip(k_pitch * tau[1], pitch_limit)
    yaw = _clip(k_yaw * tau[2], yaw_limit)
    roll = _clip(_clip(k_roll * tau[0], roll_limit), rudder_limit)
    return {'wing_bias_left': _clip(pitch - yaw, bias_limit), 'wing_bias_right': _clip(pitch + yaw, bias_limit),
            'rudder': _clip(roll, rudder_limit)}


@pytest.mark.parametrize('gain_set, k_pitch, k_yaw', [('xwing_sim', 0.25, 0.05), ('paper', 1.0, 0.3)])
def test_xwing_allocation_from_config_is_the_former_mapping(gain_set, k_pitch, k_yaw):
    """Bit for bit, over torques that reach every limit (the bag comparison with the former code is in
    docs/robots.md)."""
    ov = load_all(overrides={'attitude_node': {'gain_set': gain_set}})['attitude_node']['allocation']
    a = load_allocation('default', ov)
    rng = np.random.default_rng(1)
    for tau in rng.normal(0.0, 1.5, size=(500, 3)):
        got, want = a(tau), _xwing_formula(tau.tolist(), k_pitch, k_yaw)
        assert got == want, (tau, got, want)


def _rotation_after(robot, commands, t_s):
    from flap_sim.simulator import Simulator
    sc = {'name': 'alloc_sign', 'robot': robot, 'duration': t_s, 'seed': 1, 'ground': {'enabled': False},
          'sensor_noise': False, 'start': {'position': [0.0, 0.0, 1.5], 'rpy': [0.0, 0.0, 0.0]}}
    sim = Simulator(scenario=sc)
    sim.set_commands(commands)
    while sim.step() is None:
        pass
    return sim.true_state().R


def _rotvec(R):
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_rotvec()


def test_hummingbird_torque_commands_turn_it_the_right_way():
    """Open loop, held from the start for three flapping cycles: the allocation of +tau vs -tau about
    X (amplitude difference) and Y (stroke mean) leaves the free body turned more positively about that
    axis. Z has no channel (no cycle-averaged yaw moment from these drives)."""
    a = load_allocation('hummingbird')
    assert sorted(c.axis for c in a.channels) == [0, 1]
    t_s = 0.093                                 # three cycles at f_hover 32.4 Hz
    for axis, tau in ((0, 1.0), (1, 0.5)):
        t = np.zeros(3)
        t[axis] = tau
        plus = _rotvec(_rotation_after('hummingbird', a(t), t_s))
        minus = _rotvec(_rotation_after('hummingbird', a(-t), t_s))
        d = plus - minus
        print(f'axis {axis}: +tau {np.round(plus, 3)}, -tau {np.round(minus, 3)}')
        assert d[axis] > 0.05, (axis, plus, minus)


def _robot_copy(tmp_path, repo_root, edit):
    """The hummingbird's config copied to tmp_path with `edit(robot section)` applied (paths absolute)."""
    src = repo_root / 'config' / 'robots' / 'hummingbird.yaml'
    data = yaml.safe_load(src.read_text())
    r = data['robot']
    for b in r['multibody']['bodies']:
        if b.get('mesh'):
            b['mesh'] = str(repo_root / 'config' / b['mesh'])
    for s in r['surfaces']:
        s['table'] = [str(repo_root / 'config' / t) for t in s['table']]
    edit(r)
    p = tmp_path / 'robot.yaml'
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def test_missing_or_misspelt_allocation_is_one_clear_line(tmp_path, repo_root):
    p = _robot_copy(tmp_path, repo_root, lambda r: r.pop('allocation'))
    with pytest.raises(ConfigError, match=r"robot.allocation': missing.*Fix: add an allocation: block"):
        load_allocation(p)

    def misspell(r):
        r['allocation']['outputs']['stroke_maen'] = r['allocation']['outputs'].pop('stroke_mean')
    p = _robot_copy(tmp_path, repo_root, misspell)
    with pytest.raises(ConfigError, match=r"outputs.stroke_maen.*not an actuator command.*did you mean 'stroke_mean'"):
        load_allocation(p)

    def bad_channel(r):
        r['allocation']['outputs']['stroke_mean']['mix'] = {'pich': 1.0}
    p2 = tmp_path / 'b'
    p2.mkdir()
    p2 = _robot_copy(p2, repo_root, bad_channel)
    with pytest.raises(ConfigError, match=r"mix.pich.*no channel 'pich'.*did you mean 'pitch'"):
        load_allocation(p2)
    proc = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'run', 'hover', '--robot', str(p), '--duration',
                           '0.1', '--out', str(tmp_path / 'run'), '--no-progress'], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(p) in lines[0] and 'stroke_maen' in lines[0] and 'Fix:' in lines[0], proc.stderr


def test_hummingbird_hovers_closed_loop_with_the_same_laws():
    """tau3 + u_t1 with the default gain sets fly the tailless robot 10 s at the start point through
    its own allocation: |e_p| RMS <= 0.05 m after settling (t > 4 s). Measured, seed 1: 0.008 m
    (docs/robots.md)."""
    from flap_tools.bench.control import BenchRun, run_one
    o = run_one(BenchRun('hover', 'position', 'tau3', 'u_t1', duration_s=10.0, robot='hummingbird'))
    assert o.finished, o.end_detail
    t, err = o.series['t_s'], o.series['err']
    settled = err[t > 4.0]
    rms = float(np.sqrt(np.mean(settled ** 2)))
    print(f'hummingbird hover: |e_p| RMS {rms:.4f} m, max {float(settled.max()):.4f} m (t > 4 s)')
    assert rms <= 0.05, rms
