"""Closed loop with the real simulator (MuJoCo + blade elements): allocation signs, hover, ROS == embedded.

All slow (seconds to minutes of simulation). The ROS one runs the real graph (every node a process,
DDS on loopback, lockstep) through `flap launch`.
"""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.slow

from flap_msgs_py import contract as C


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
    """The shipped allocation (config/robot.yaml with config/control.yaml's default gain set 'xwing_sim': difference -> Z yaw,
    rudder -> X roll) turns the free robot the right way about each body axis (docs/model.md 4.7: 'a
    positive pitch torque command must pitch the robot positively about body Y'): a torque command +tau
    vs -tau about axis i, held from the start, leaves the body rotated more positively about i after two
    flapping cycles. Pitch and yaw also dominate the other axes. The rudder's roll is right-signed but
    weak, and it couples into yaw (measured with 8 substeps: +0.045 rad about X vs -0.197 about Z for
    +-0.3 rad), so only its sign is asserted. Also the held-body cycle-mean pitch moment of the common
    bias is positive."""
    from flap_control.allocation import load_allocation
    from flap_control.params import load_all
    alloc = load_allocation('default', load_all()['attitude_node']['allocation'])
    ch = {c.name: c for c in alloc.channels}
    diff_axis, rudder_axis = ch['yaw'].axis, ch['roll'].axis
    t_s = 0.142                                     # two cycles at f_hover 14.1 Hz
    base = _free_rotation({}, t_s)
    # torques that ask for a 0.1 rad common bias, a 0.2 rad bias difference, a 0.3 rad rudder
    sizes = {1: 0.1 / abs(ch['pitch'].gain), diff_axis: 0.1 / abs(ch['yaw'].gain), rudder_axis: 0.3 / abs(ch['roll'].gain)}
    for axis, tau in sizes.items():
        t = np.zeros(3)
        t[axis] = tau
        plus = _rotvec(base.T @ _free_rotation(alloc(t), t_s))
        minus = _rotvec(base.T @ _free_rotation(alloc(-t), t_s))
        d = plus - minus
        assert d[axis] > (0.02 if axis == rudder_axis else 0.05), (axis, plus, minus)
        if axis == diff_axis:
            other = 2 if axis == 0 else 0
            assert d[axis] > abs(d[other]), (axis, plus, minus)
    held = _mean_aero_moment(alloc([0.0, sizes[1] * 2.0, 0.0])) - _mean_aero_moment({})
    assert held[1] > 0, held


def test_embedded_closed_loop_runs_every_controller_and_reports_loss():
    """The bench's run function flies each trajectory controller (tau3 inside) in the embedded runner
    and says whether the robot was kept: the run either lasts its duration or names its end."""
    from flap_tools.bench.control import BenchRun, run_one
    for ctl in ('u_t1', 'u_t2', 'u_t3'):
        o = run_one(BenchRun('hover', 'position', 'tau3', ctl, duration_s=1.0))
        assert not o.error, o.error
        assert o.end_reason in ('duration', 'ground_contact', 'runaway', 'nan_state'), o.end_reason
        assert o.finished == (o.end_reason == 'duration')
        assert o.max is not None and np.isfinite(o.rms)
        assert len(o.series['t_s']) >= 50 * o.sim_time_s


@pytest.mark.slow
@pytest.mark.parametrize('attitude, trajectory, rms_bound', [('tau3', 'u_t1', 0.05), ('tau1', 'u_t2', 0.3)])
def test_embedded_closed_loop_hovers_at_start_point(attitude, trajectory, rms_bound):
    """docs/model.md section 4: the embedded closed loop hovers at 1.5 m for 10 s with position error below
    0.3 m after settling (t > 4 s), with the default gains (set 'xwing_sim'). Measured, seeds 1-3: the
    proposed tau3 + u_t1 |e_p| RMS 0.0087-0.0096 m, max 0.019-0.021 m; tau1 + u_t2 (no disturbance
    feed-forward, so it sags under the thrust-to-frequency model error) RMS 0.248 m, max 0.26 m."""
    from flap_tools.bench.control import BenchRun, run_one
    o = run_one(BenchRun('hover', 'position', attitude, trajectory, duration_s=10.0))
    assert o.finished, o.end_detail
    t, err = o.series['t_s'], o.series['err']
    settled = err[t > 4.0]
    assert float(settled.max()) < 0.3, float(settled.max())
    assert float(np.sqrt(np.mean(settled ** 2))) < rms_bound, settled


def test_paper_allocation_runs_a_bias_limit_cycle_the_default_does_not():
    """Why the default gain set scales the allocation (config/control.yaml attitude_node): with the
    paper's allocation gains the wing biases swing bang-bang at 5-7 Hz while tau1 + u_t2 hovers
    (measured bias std 0.57 rad over t > 1 s), with 'xwing_sim' they stay nearly still (0.03-0.07)."""
    from flap_tools.bench.control import BenchRun, TickRecorder
    from flap_control.stack import ControlStack
    from flap_tools.runner import run_scenario
    from flap_sim.simulator import Simulator
    std = {}
    for name in ('paper', 'xwing_sim'):
        spec = BenchRun('hover', 'position', 'tau1', 'u_t2', duration_s=3.0)
        sim = Simulator(scenario=spec.scenario())
        stack = ControlStack.from_config(task='hover', attitude_controller='tau1', trajectory_controller='u_t2',
                                         robot=sim.robot.source, overrides={'attitude_node': {'gain_set': name}})
        rec = TickRecorder(stack, sim)
        res = run_scenario(sim.scenario, simulator=sim, controller=rec, out_dir=None, log=lambda s: None)
        assert res.success, (name, res.end_reason)
        a = rec.arrays()
        std[name] = float(a['cmd'][a['t_s'] > 1.0, :2].std(axis=0).max())
    assert std['paper'] > 0.3 > 0.15 > std['xwing_sim'], std


def _hover_bias(attitude: str, trajectory: str = 'u_t1', duration_s: float = 3.0, overrides=None):
    """(bias-command std over t > 1 s (rad, largest of the two), fraction of the common bias's power
    within +-1 Hz of half the flapping frequency, that half frequency (Hz)): a hover with the default
    gains (or `overrides`)."""
    from scipy.signal import welch

    from flap_control.stack import ControlStack
    from flap_sim.simulator import Simulator
    from flap_tools.bench.control import BenchRun, TickRecorder
    from flap_tools.runner import run_scenario
    spec = BenchRun('hover', 'position', attitude, trajectory, duration_s=duration_s)
    sim = Simulator(scenario=spec.scenario())
    stack = ControlStack.from_config(task='hover', attitude_controller=attitude, trajectory_controller=trajectory,
                                     robot=sim.robot.source, overrides=overrides)
    rec = TickRecorder(stack, sim)
    res = run_scenario(sim.scenario, simulator=sim, controller=rec, out_dir=None, log=lambda s: None)
    assert res.success, res.end_reason
    a = rec.arrays()
    keep = a['t_s'] > 1.0
    bias = a['cmd'][keep, :2]
    common = bias.mean(axis=1)
    fs = 1.0 / float(np.median(np.diff(a['t_s'])))
    f, P = welch(common - common.mean(), fs=fs, nperseg=min(128, len(common)))
    half = 0.5 * stack.robot.f_hover_hz
    near = np.abs(f - half) <= 1.0
    return float(bias.std(axis=0).max()), float(P[near].sum() / P.sum()), half


# Measured (seed 1, 3 s): the default set leaves tau2 and tau3 in the pitch-loop bias cycle at half the
# flapping frequency (std 0.19 and 0.25 rad at 6.5-7 Hz; docs/control_tuning.md): the pitch loop's
# small-signal gain that removes it (k_Omega 0.05, eps 1, phi_v 10: std 0.04) costs task b1 (Psi RMS
# 0.06 -> 0.3). Strict: the marks fail once the default set hovers them clean.
_CYCLE = pytest.mark.xfail(strict=True, reason='default set: tau2/tau3 keep the half-flap-frequency bias cycle '
                                                '(docs/control_tuning.md)')


@pytest.mark.parametrize('attitude', ['tau1', pytest.param('tau2', marks=_CYCLE), pytest.param('tau3', marks=_CYCLE)])
def test_default_gains_hover_without_a_bias_cycle_at_half_the_flap_frequency(attitude):
    """Guard of the 5-7 Hz bias limit cycle (config/control.yaml attitude_node): with the default set
    and u_t1, the wing-bias command's std stays below 0.1 rad and at most a third of its power lies
    within 1 Hz of half the flapping frequency (where the cycle locks)."""
    std, frac, half = _hover_bias(attitude)
    assert std < 0.1 and frac < 1.0 / 3.0, (attitude, std, frac, half)
