"""One scenario in the ROS graph (every node a process, real DDS on loopback, sim_node in lockstep)
and in the embedded runner (ControlStack, no DDS) gives the same metrics within 1 %.

Measured (2026-12-13): the ground truth of both runs is bit-identical and so are the four metrics
(hover 1 s: pos_err_rms 0.052274 m both; ventral circle 3 s: psi_rms 0.265021 both). What it took:
the reference node holds a tick triggered before its due pose (executor callback order), the ESO
applies each thrust command from its stamp, sim_node waits for the control nodes and the recorder
and does not repeat its last samples, and the analysis puts samples at their header stamps."""
from __future__ import annotations

import math

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.ros]


def _embedded(scenario: dict, out_dir, task, att, traj, prime: bool):
    """The embedded run. prime: like sim_node when the control nodes caught the initial state, the
    t = 0 samples go to the controller and its t = 0 tick answers before the first step; otherwise
    (the runner's way, and sim_node's when DDS discovery had not matched the control nodes' sensor
    subscriptions yet and the t = 0 tick was stepped over) the controller starts at the first step."""
    from flap_msgs_py import contract as C
    from flap_msgs_py.conversions import joint_state_to_dict
    from flap_sim.messages import SimOutputs
    from flap_tools.runner import run_scenario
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


def _ground_truth(bag) -> dict:
    """{stamp_ns: (x, y, z, qx, qy, qz, qw)} of /flap/ground_truth/odom."""
    from flap_msgs_py import contract as C
    from flap_msgs_py.bag import open_bag
    out = {}
    for _topic, _t, msg in open_bag(bag).messages(topics=[C.GROUND_TRUTH.name]):
        st, p, q = msg.header.stamp, msg.pose.pose.position, msg.pose.pose.orientation
        out[st.sec * 1_000_000_000 + st.nanosec] = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    return out


def _first_sample_s(bag, topics) -> float:
    """The latest, over topics, of each topic's first sample time (s, header stamps, analysis axis)."""
    from flap_tools.analysis.runlog import load_run
    run = load_run(bag)
    firsts = [run.series[name].t_s[0] for name in topics if name in run.series and len(run.series[name].t_s)]
    return max(firsts) if firsts else math.inf


@pytest.mark.parametrize('task,att,traj,dur,layout', [('hover', 'tau3', 'u_t1', 1.0, 'per_node'),
                                                       ('v_circle', 'tau3', 'u_t1', 3.0, 'per_node'),
                                                       ('v_circle', 'tau3', 'u_t1', 3.0, 'composed')])
def test_ros_lockstep_matches_embedded(tmp_path, task, att, traj, dur, layout):
    """Same ground truth (every common sample within 1e-9) and the same metrics within 1 % over the
    span where the ROS bag holds every scored topic: the recorder's subscriptions to the control
    nodes' reliable topics can match late on a loaded machine (seen: the first 0.47 s of /flap/odom
    and the setpoints missing from the bag while the nodes computed them), which is a recording
    gap, not a control difference; the test says how much it skipped. Whether the graph's t = 0
    tick saw the t = 0 samples depends on DDS discovery, so the embedded runner flies both starts
    (with and without that tick) and the graph must equal one of them. A graph run that did not
    connect (ticks held after t = 0) or equals neither (a sample lost or late under load: seen with
    the machine's two cores busy) is started once more, with the first run's reason printed. Both layouts
    of the graph: every control node a process, and the five composed into one (control_node)."""
    from flap_tools.analysis.metrics import analyze_bag
    from flap_tools.bench.control import BenchRun
    from flap_tools.rosgraph import run_graph
    spec = BenchRun(task, 'position', att, traj, duration_s=dur)
    sc = spec.scenario()
    sc['publish'] = {'ground_truth': 100.0, 'clock': 1000.0, 'status': 1.0}   # what the metrics need
    sc['ground'] = {'enabled': False, 'end_on_contact': False}                 # score the whole span
    for k in ('joint_states', 'aero_wrench', 'aero_elements', 'aero_markers', 'induced_velocity'):
        sc['publish'][k] = 0.0
    embedded = {prime: _embedded(sc, tmp_path / f'embedded_{"t0" if prime else "no_t0"}', task, att, traj, prime=prime)
                for prime in (True, False)}
    for run in embedded.values():
        assert run.success, run.end_detail
    g_emb_all = {prime: _ground_truth(run.bag_path) for prime, run in embedded.items()}

    def differences(out):
        g_ros = _ground_truth(out)
        best = None
        for prime, g_emb in g_emb_all.items():
            common = sorted(set(g_emb) & set(g_ros))
            worst = max(max(abs(a - b) for a, b in zip(g_emb[k], g_ros[k])) for k in common) if common else math.inf
            if best is None or worst < best[1]:
                best = (prime, worst, len(common), len(g_emb))
        return best

    for attempt in (1, 2):
        out = tmp_path / f'ros{attempt}'
        ros = run_graph(sc, out, task=task, attitude_controller=att, trajectory_controller=traj,
                        pacing='lockstep', timeout_s=240, layout=layout)
        assert ros['exit_code'] == 0, ros['output'][-3000:]
        held = [ln for ln in ros['output'].splitlines() if 'holding the last commands' in ln]
        missed_start = any('t = 0.000 s' in ln for ln in held)
        prime, worst, n_common, n_emb = differences(out)
        if (len(held) <= int(missed_start) and worst < 1e-9) or attempt == 2:
            break
        print(f'attempt 1: {len(held)} lockstep ticks held, ground truth off by {worst:.2e} from both embedded '
              f'starts (a sample lost or late under load); starting again')
    assert len(held) == int(missed_start), held          # no tick after the start was stepped over
    assert n_common >= 0.95 * n_emb, (n_common, n_emb)
    assert worst < 1e-9, worst
    emb = embedded[prime]
    start = _first_sample_s(out, ('ground_truth', 'pos_sp', 'att_sp'))
    assert start <= 0.5 * dur, f'the ROS bag lacks the first {start:.2f} s of a scored topic'
    print(f'{task}: ground truth equal at {n_common} samples (max diff {worst:.1e}, embedded start '
          f'{"with" if prime else "without"} the t = 0 tick); scored from {start:.2f} s')
    window = (start, dur)
    m_emb, m_ros = analyze_bag(emb.bag_path, window=window), analyze_bag(out, window=window)
    for key in ('pos_err_max', 'pos_err_rms', 'psi_max', 'psi_rms'):
        a, b = m_emb.get(key), m_ros.get(key)
        if a is None and b is None:
            continue
        assert a is not None and b is not None and math.isfinite(a) and math.isfinite(b), (key, a, b)
        assert b == pytest.approx(a, rel=0.01, abs=1e-6), (key, a, b)
