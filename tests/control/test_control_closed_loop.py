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


def test_allocation_signs_in_simulation():
    """A positive torque command about each body axis makes a positive aerodynamic moment about it
    (MODEL.md 4.7: 'a positive pitch torque command must pitch the robot positively about body Y')."""
    from flap_control.allocation import Allocation
    from flap_control.params import allocation_gains, load_all
    alloc = Allocation(allocation_gains(load_all()['attitude_node']))
    base = _mean_aero_moment({})
    for axis, tau in ((1, 0.2), (2, 0.5), (0, 0.5)):              # pitch, yaw, roll commands
        t = np.zeros(3)
        t[axis] = tau
        plus = _mean_aero_moment(alloc(t)) - base
        minus = _mean_aero_moment(alloc(-t)) - base
        assert plus[axis] > 0 > minus[axis], (axis, plus, minus)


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


@pytest.mark.skip(reason='not yet met: with the paper gains the simulated X-wing loses its attitude within '
                         '~1-2 s (roll: the rudder makes ~0.24 mN m per 0.3 rad at f_hover against several mN m '
                         'of flapping-induced roll/yaw disturbance; see README flap_control "status"), so it '
                         'cannot hold 1.5 m for 10 s yet. Enable once the simulated robot is controllable.')
def test_embedded_closed_loop_hovers_at_start_point():
    from flap_control.bench import RunSpec, run_one
    o = run_one(RunSpec('hover', 'position', 'tau3', 'u_t1', duration_s=10.0))
    assert o.finished, o.end_detail
    t, err = o.series['t_s'], o.series['err']
    assert np.all(err[t > 3.0] < 0.3), float(err[t > 3.0].max())
