"""Mocap processing: body rate from successive rotations with source stamps, dropouts."""
from __future__ import annotations

import math

import numpy as np

from flap_msgs_py.conversions import rot_from_euler_zyx
from flap_bridge.mocap import PoseProcessor, so3_log


def test_so3_log_matches_rotation_vector():
    rng = np.random.default_rng(3)
    for _ in range(50):
        w = rng.normal(size=3)
        w *= rng.uniform(0, 3.1) / np.linalg.norm(w)
        th = np.linalg.norm(w)
        K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / th
        R = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
        assert np.allclose(so3_log(R), w, atol=1e-6)


def test_pose_processor_rate_from_stamps_and_dropouts():
    proc = PoseProcessor(dropout_s=0.05, rate_filter_w_n=2 * math.pi * 30, rate_filter_zeta=0.8)
    omega_true = np.array([0.5, -1.0, 2.0])   # body rad/s, constant
    dt_ns = 10_000_000
    R = rot_from_euler_zyx(0.1, 0.2, 0.3)
    last = None
    t = 0
    for k in range(100):
        th = np.linalg.norm(omega_true) * dt_ns * 1e-9
        K = np.array([[0, -omega_true[2], omega_true[1]], [omega_true[2], 0, -omega_true[0]],
                      [-omega_true[1], omega_true[0], 0]]) / np.linalg.norm(omega_true)
        R = R @ (np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K)
        t += dt_ns
        last = proc.update(t, [0, 0, 1], R)
    assert last.valid and not last.dropout
    assert np.allclose(last.omega_body, omega_true, atol=1e-3)
    bad = proc.update(t + dt_ns, [float('nan')] * 3, np.full((3, 3), np.nan))
    assert not bad.valid and bad.dropout and proc.dropouts == 1
    again = proc.update(t + 2 * dt_ns, [0, 0, 1], R)
    assert again.valid and again.omega_body is None      # no rate across the dropout
    gap = proc.update(t + 20 * dt_ns, [0, 0, 1], R)
    assert gap.dropout and proc.dropouts == 2
