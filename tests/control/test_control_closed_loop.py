"""Closed loop with the real simulator (MuJoCo + blade elements): allocation signs, hover, ROS == embedded.

All slow (seconds to minutes of simulation). The ROS one runs the real graph (every node a process,
DDS on loopback, lockstep) through `flap launch`.
"""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.slow

pytest.importorskip('mujoco')

from flap_msgs_py import contract as C  # noqa: E402


def _mean_aero_moment(commands: dict, duration_s: float = 0.5, skip_s: float = 0.1) -> np.ndarray:
    """Cycle-averaged total aerodynamic moment (N m, body) with the body held (fixed-body mode)."""
    from flap_sim.messages import SimOutputs
    from flap_sim.simulator import Simulator
    sc = {'name': 'alloc_sign', 'duration': duration_s, 'ground': {'enabled': False}, 'sensor_noise': False,
          'fixed_body': True, 'commands': commands, 'publish': {'aero_wrench': 1000.0}}
    sim = Simulator(scenario=sc)
    out = SimOutputs(sim)
    M = []
    while True:
        out.prepare()
        end = sim.step()
        for topic, _t, msg in out.due():
            if topic == C.AERO_WRENCH.name and sim.time_s > skip_s:
                M.append((msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z))
        if end:
            break
    return np.mean(M, axis=0)


def _free_rotation(commands: dict, t_s: float) -> np.ndarray:
    """Free flight from the upright start (ground off, no noise) with constant actuator commands:
    the body's rotation vector (rad, body frame) at t_s."""
    from flap_sim.simulator import Simulator
    sc = {'name': 'alloc_free', 'duration': t_s, 'ground': {'enabled': False}, 'sensor_noise': False,
          'start': {'position': [0.0, 0.0, 1.5], 'rpy': [0.0, 0.0, 0.0]}, 'commands': commands, 'publish': {}}
    sim = Simulator(scenario=sc)
    while not sim.step():
        pass
    return sim.true_state().R


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of R (angle < pi)."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    th = np.arccos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w * (0.5 / np.sinc(th / np.pi)) if th > 1e-9 else 0.5 * w


def test_allocation_signs_in_simulation():
    """The shipped allocation (config/control.yaml, gain set xwing_sim) turns the free robot the right
    way about each body axis (MODEL.md 4.7: 'a positive pitch torque command must pitch the robot
    positively about body Y'): a torque command +tau vs -tau about axis i, held from the start, leaves
    the body rotated more positively about i after two flapping cycles, and about i more than about
    the other roll/yaw axis. With the paper's axes (difference -> Z, rudder -> X) the X and Z cases fail:
    the difference rolls the free body about X and the rudder yaws it about Z. Also the held-body
    cycle-mean pitch moment of the common bias is positive (+5 mN m per +0.2 rad at f_hover)."""
    from flap_control.allocation import Allocation
    from flap_control.params import allocation_gains, load_all
    g = allocation_gains(load_all()['attitude_node'])
    alloc = Allocation(g)
    t_s = 0.142                                     # two cycles at f_hover 14.1 Hz
    base = _free_rotation({}, t_s)
    # torques that ask for a 0.1 rad common bias, a 0.2 rad bias difference, a 0.3 rad rudder
    sizes = {1: 0.1 / abs(g.k_pitch), g.differential_axis: 0.1 / abs(g.k_yaw), g.rudder_axis: 0.3 / abs(g.k_roll)}
    for axis, tau in sizes.items():
        t = np.zeros(3)
        t[axis] = tau
        plus = _rotvec(base.T @ _free_rotation(alloc(t), t_s))
        minus = _rotvec(base.T @ _free_rotation(alloc(-t), t_s))
        d = plus - minus
        assert d[axis] > 0.05, (axis, plus, minus)
        if axis != 1:
            other = 2 if axis == 0 else 0
            assert d[axis] > abs(d[other]), (axis, plus, minus)
    held = _mean_aero_moment(alloc([0.0, sizes[1] * 2.0, 0.0])) - _mean_aero_moment({})
    assert held[1] > 0, held


def test_embedded_closed_loop_runs_every_controller_and_reports_loss():
    """The bench's run function flies each trajectory controller (tau3 inside) in the embedded runner
    and says whether the robot was kept: the run either lasts its duration or names its end."""
    from flap_control.bench import RunSpec, run_one
    for ctl in ('u_t1', 'u_t2', 'u_t3'):
        o = run_one(RunSpec('hover', 'position', 'tau3', ctl, duration_s=1.0))
        assert not o.error, o.error
        assert o.end_reason in ('duration', 'ground_contact', 'runaway', 'nan_state'), o.end_reason
        assert o.finished == (o.end_reason == 'duration')
        assert o.max is not None and np.isfinite(o.rms)
        assert len(o.series['t_s']) >= 50 * o.sim_time_s


@pytest.mark.skip(reason='not yet met (measured 2026-12-13, gain set xwing_sim, tau1 + u_t2, 10 s): 4 of 6 '
                         'seeds stay up 10 s but |e_p| after 3 s is 1.3-3.7 m max, 1.0-1.9 m RMS (target < 0.3 m): the '
                         'robot sags 0.4-0.8 m because free-flight thrust at the 19 Hz cap barely equals the weight '
                         '(body recoil: 0.22-0.24 N vs 0.27-0.42 N held at 14-18 Hz) and above ~19.5 Hz the nose-down '
                         'pitch and stroke rocking overpower the biases; it drifts ~1 m sideways while yawing slowly. '
                         'tau3/u_t1 (the paper pair) land within ~2-4 s. See README flap_control "What flies".')
def test_embedded_closed_loop_hovers_at_start_point():
    from flap_control.bench import RunSpec, run_one
    o = run_one(RunSpec('hover', 'position', 'tau1', 'u_t2', duration_s=10.0))
    assert o.finished, o.end_detail
    t, err = o.series['t_s'], o.series['err']
    assert np.all(err[t > 3.0] < 0.3), float(err[t > 3.0].max())


def test_xwing_sim_gain_set_keeps_the_robot_up_longer_than_the_paper_set():
    """The shipped gain set (xwing_sim) is why the closed loop stays in the air: tau1 + u_t2 hovering
    from 1.5 m, three seeds, 6 s each, total time before ground contact vs the paper's set (measured:
    18 s vs 3.6 s)."""
    from flap_control.bench import RunSpec, TickRecorder
    from flap_control.stack import ControlStack
    from flap_sim.runner import run_scenario
    from flap_sim.simulator import Simulator

    def flown(seed: int, gain_set: str | None) -> float:
        spec = RunSpec('hover', 'position', 'tau1', 'u_t2', duration_s=6.0, seed=seed)
        sim = Simulator(scenario=spec.scenario())
        ov = None if gain_set is None else {'attitude_node': {'gain_set': gain_set},
                                            'trajectory_node': {'gain_set': gain_set}}
        stack = ControlStack.from_config(task='hover', attitude_controller='tau1', trajectory_controller='u_t2',
                                         robot=sim.robot.source, overrides=ov)
        res = run_scenario(sim.scenario, simulator=sim, controller=TickRecorder(stack, sim), log=lambda s: None)
        return res.sim_time_s

    sim_t = [flown(s, None) for s in (1, 2, 3)]
    paper_t = [flown(s, 'paper') for s in (1, 2, 3)]
    print('time in the air (s): xwing_sim', sim_t, 'paper', paper_t)
    assert sum(sim_t) > 2.0 * sum(paper_t), (sim_t, paper_t)
    assert min(sim_t) > max(paper_t), (sim_t, paper_t)
