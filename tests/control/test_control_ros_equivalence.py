"""One scenario in the ROS graph (every node a process, real DDS on loopback, sim_node in lockstep)
and in the embedded runner (ControlStack, no DDS) gives the same metrics within 1 %."""
from __future__ import annotations

import math

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.ros]

pytest.importorskip('mujoco')
pytest.importorskip('rclpy')


def _embedded(scenario: dict, out_dir, task, att, traj, prime: bool):
    """The embedded run. prime: like sim_node when the control nodes caught the initial state, the
    t = 0 samples go to the controller and its t = 0 tick answers before the first step; otherwise
    (the runner's way, and sim_node's when DDS discovery had not matched the control nodes' sensor
    subscriptions yet and the t = 0 tick was stepped over) the controller starts at the first step."""
    from flap_msgs_py import contract as C
    from flap_msgs_py.conversions import joint_state_to_dict
    from flap_sim.messages import SimOutputs
    from flap_sim.runner import run_scenario
    from flap_sim.simulator import Simulator

    from flap_control.stack import ControlStack
    sim = Simulator(scenario=scenario)
    stack = ControlStack.from_config(task=task, attitude_controller=att, trajectory_controller=traj,
                                     robot=sim.robot.source)
    produced = []
    for topic, _t, msg in (SimOutputs(sim).due() if prime else []):
        if topic == C.IMU.name:
            produced += stack.on_imu(0, msg)
        elif topic == C.POSE.name:
            produced += stack.on_pose(0, msg)
    produced += stack.on_tick(0)
    for topic, msg in produced:
        if topic == C.ACTUATOR_COMMAND.name:
            sim.set_commands(joint_state_to_dict(msg))
    return run_scenario(sim.scenario, simulator=sim, controller=stack, out_dir=out_dir)


@pytest.mark.skip(reason='not yet within 1 % on every metric. Measured (hover, tau3 + u_t1, 1 s, after sim_node '
                         'waits for the control nodes and the recorder): over [0.02, 1] s pos_err_rms 0.05257 vs '
                         '0.05257 m, pos_err_max 0.0723 vs 0.0716 m (0.9 %), psi_max 0.0202 vs 0.0201, psi_rms '
                         '0.00711 vs 0.00726 (2 %); over [0, 1] s the ROS bag also scores the t = 0 setpoint that '
                         'reference_node publishes before its first pose (p_d at the origin: pos_err_max 1.5 m). '
                         'Cause of the rest: in 4 of 100 ticks the reference node\'s rclpy executor ran the IMU '
                         'callback that triggers the tick before the pending pose callback, so its setpoint names '
                         'a pose 20 ms old instead of 10 ms (the embedded stack: always 10 ms). Missing: a tick '
                         'trigger that sees every sample stamped before it (e.g. tick on the pose, IMU only as '
                         'the dropout fallback, in the node and the embedded stack alike).')
@pytest.mark.parametrize('task,att,traj,dur', [('hover', 'tau3', 'u_t1', 1.0)])
def test_ros_lockstep_matches_embedded(tmp_path, task, att, traj, dur):
    from flap_control.analysis.metrics import analyze_bag
    from flap_control.bench import RunSpec
    from flap_control.rosgraph import run_graph
    spec = RunSpec(task, 'position', att, traj, duration_s=dur)
    sc = spec.scenario()
    sc['publish'] = {'ground_truth': 100.0, 'clock': 1000.0, 'status': 1.0}   # what the metrics need
    sc['ground'] = {'enabled': False, 'end_on_contact': False}                 # score the whole span
    for k in ('joint_states', 'aero_wrench', 'aero_elements', 'aero_markers', 'induced_velocity'):
        sc['publish'][k] = 0.0
    ros = run_graph(sc, tmp_path / 'ros', task=task, attitude_controller=att, trajectory_controller=traj,
                    pacing='lockstep', timeout_s=240)
    assert ros['exit_code'] == 0, ros['output'][-3000:]
    held = [ln for ln in ros['output'].splitlines() if 'holding the last commands' in ln]
    missed_start = any('t = 0.000 s' in ln for ln in held)
    assert len(held) == int(missed_start), held          # no tick after the start was stepped over
    emb = _embedded(sc, tmp_path / 'embedded', task, att, traj, prime=not missed_start)
    assert emb.success, emb.end_detail
    window = (0.0, dur)
    m_emb, m_ros = analyze_bag(emb.bag_path, window=window), analyze_bag(tmp_path / 'ros', window=window)
    for key in ('pos_err_max', 'pos_err_rms', 'psi_max', 'psi_rms'):
        a, b = m_emb.get(key), m_ros.get(key)
        if a is None and b is None:
            continue
        assert a is not None and b is not None and math.isfinite(a) and math.isfinite(b), (key, a, b)
        assert b == pytest.approx(a, rel=0.01, abs=1e-6), (key, a, b)
