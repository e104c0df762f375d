"""Simulator.snapshot/restore/set_root_state (used by `flap predict` to start windows on the wings'
periodic orbit): a restored run repeats bit for bit, and set_root_state moves only the root."""
from __future__ import annotations

import numpy as np

from flap_sim.simulator import Simulator

SCENARIO = {'name': 'snap', 'robot': 'default', 'duration': 1.0, 'ground': {'enabled': False}, 'sensor_noise': False}


def _run(sim, n):
    sim.run(n)
    ts = sim.true_state()
    return np.concatenate([ts.position_m, ts.R.ravel(), ts.omega_body_rad_s, sim.data.qpos, sim.data.qvel])


def test_restore_repeats_the_run_bit_for_bit():
    sim = Simulator(scenario=SCENARIO)
    sim.run(30)
    snap = sim.snapshot()
    first = _run(sim, 40)
    sim.restore(snap)
    assert sim.step_count == 30
    second = _run(sim, 40)
    assert np.array_equal(first, second)


def test_set_root_state_moves_only_the_root():
    sim = Simulator(scenario=SCENARIO)
    sim.run(30)
    joints = sim.data.qpos[sim.root.joint_qadr].copy()
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    sim.set_root_state([0.1, 0.2, 1.0], R, [0.0, 0.0, 0.5], [0.0, 1.0, 0.0])
    ts = sim.true_state()
    assert np.allclose(ts.position_m, [0.1, 0.2, 1.0]) and np.allclose(ts.R, R)
    assert np.allclose(ts.velocity_m_s, [0.0, 0.0, 0.5]) and np.allclose(ts.omega_body_rad_s, [0.0, 1.0, 0.0])
    assert np.array_equal(sim.data.qpos[sim.root.joint_qadr], joints)
