"""Tune the two position PD gains of a hover controller with the Gymnasium environment (random search).

    python -m flap_tools.examples.tune_hover_pd [--evaluations 24] [--seed 1]

The policy flies flap_tools/Task-v0 (task hover, action 'torque': body torque + thrust through the
attitude node's allocation) from the observation alone: position PD on the pose samples (velocity by
differences of successive poses) -> desired acceleration u = -k_p (p - p_d) - k_v (v - v_d) + g e3,
R_d tilts body Z onto u (flap_control.desired_attitude.tilt_rotation), thrust a_T = |u|, and the
attitude PD tau = -k_R e_R(R, R_d) - k_Omega omega_f (R: the pose orientation; omega_f: the step's
mean gyro through a first-order low-pass whose time constant is well above the flapping period).
The search tunes (k_p, k_v), k_R and k_Omega fixed: a log-normal random search around the best
point so far, each candidate scored by the mean episode return over the same seeds (common random
numbers). Settings: config/gym.yaml tune_hover_pd. Prints each evaluation, then the best gains,
their return and the start point's.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np


class HoverPD:
    """The policy of the module docstring."""

    def __init__(self, k_R: float, k_Omega: float, k_p: float, k_v: float, g: float, dt: float, rate_tau: float):
        from flap_control.desired_attitude import tilt_rotation
        self._tilt = tilt_rotation
        self.k_R, self.k_W, self.k_p, self.k_v, self.g, self.dt = k_R, k_Omega, k_p, k_v, g, dt
        self._a = dt / (rate_tau + dt)          # first-order low-pass of the rates (below the flapping)
        self._p_last = None
        self._w = np.zeros(3)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        from flap_msgs_py.so3 import e_R
        from flap_sim.gym import OBS_LAYOUT as L
        p, p_d, v_d = obs[L['position']].astype(float), obs[L['p_d']].astype(float), obs[L['v_d']].astype(float)
        v = np.zeros(3) if self._p_last is None else (p - self._p_last) / self.dt
        self._p_last = p
        u = -self.k_p * (p - p_d) - self.k_v * (v - v_d) + np.array([0.0, 0.0, self.g])
        n = float(np.linalg.norm(u))
        R_d = self._tilt(u / n, 1e-9)
        x, y, z, w = obs[L['pose_quat']].astype(float)
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        self._w += self._a * (obs[L['gyro_mean']].astype(float) - self._w)
        tau = -self.k_R * e_R(R, R_d) - self.k_W * self._w
        return np.array([tau[0], tau[1], tau[2], n], dtype=np.float32)


def episode_return(env, gains, cfg, seed: int) -> float:
    w = env.unwrapped
    policy = HoverPD(cfg['k_R'], cfg['k_Omega'], gains[0], gains[1], env.a_hover, w.control_period_s,
                     cfg['rate_time_constant'])
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, r, term, trunc, _ = env.step(np.clip(policy(obs), env.action_space.low, env.action_space.high))
        total += r
        if term or trunc:
            return total


def main(argv: list[str] | None = None) -> int:
    from flap_sim.gym import load_gym_settings
    from flap_tools.gym import make_task_env
    cfg = load_gym_settings()['tune_hover_pd']
    ap = argparse.ArgumentParser(prog='python -m flap_tools.examples.tune_hover_pd',
                                 description=__doc__.split('\n\n')[0])
    ap.add_argument('--evaluations', type=int, default=cfg['evaluations'], help='candidates scored after the start point')
    ap.add_argument('--seed', type=int, default=1, help='search seed (the episodes use seeds 1..episodes)')
    args = ap.parse_args(argv)
    env = make_task_env(task='hover', action='torque', duration_s=cfg['episode_duration'])
    seeds = list(range(1, cfg['episodes'] + 1))
    rng = np.random.default_rng(args.seed)

    def score(g):
        return float(np.mean([episode_return(env, g, cfg, s) for s in seeds]))

    t0 = time.perf_counter()
    start = np.array([cfg['k_p'], cfg['k_v']], dtype=float)
    best, best_j = start, score(start)
    start_j = best_j
    print(f'start   k_p={start[0]:.3f} k_v={start[1]:.3f} return {best_j:9.2f} '
          f'(k_R={cfg["k_R"]:g}, k_Omega={cfg["k_Omega"]:g} fixed)', flush=True)
    for i in range(args.evaluations):
        cand = best * np.exp(rng.normal(0.0, cfg['spread'], 2))
        j = score(cand)
        mark = ''
        if j > best_j:
            best, best_j, mark = cand, j, '  (best)'
        print(f'eval {i + 1:>2} k_p={cand[0]:.3f} k_v={cand[1]:.3f} return {j:9.2f}{mark}', flush=True)
    steps = cfg['episode_duration'] / env.unwrapped.control_period_s
    print(f'best k_p={best[0]:.3f} k_v={best[1]:.3f}: mean return {best_j:.2f} (start {start_j:.2f}; '
          f'0 is perfect, -{env.unwrapped.settings["reward"]["cost_cap"] * steps:.0f} a crash at once) '
          f'over seeds {seeds}, {cfg["episode_duration"]:g} s episodes; {(args.evaluations + 1) * len(seeds)} episodes '
          f'in {time.perf_counter() - t0:.1f} s')
    return 0 if math.isfinite(best_j) else 1


if __name__ == '__main__':
    sys.exit(main())
