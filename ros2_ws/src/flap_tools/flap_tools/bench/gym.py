"""`flap bench gym [--duration S] [--envs N] [--repeats R]`: speed of the Gymnasium environment.

Times, in the same run (best of --repeats, after one warm-up episode of each):
- flap_sim/Hover-v0 stepped with the hover action (env steps/s, real-time factor per env; the
  reset, which builds a new Simulator, is timed apart);
- the same scenario in the embedded runner, open loop without a bag and closed loop with its
  ControlStack without a bag (flap_tools.runner.run_scenario), the baselines;
- gymnasium.vector.SyncVectorEnv of --envs (default 16) environments with different seeds, and the same with
  flap_sim.gym_vector.BatchFlapVectorEnv (one batch of simulators) (steps/s of all, rtf per env).
Each rtf is simulated seconds per wall second and per CPU second of this process (the machine may be
shared: the CPU figure depends less on the other load). Last line: `gym_rtf=<x> gym_rtf_cpu=<x>
runner_rtf_cpu=<x> ratio_gym_runner=<x>` (CPU-based; ratio = env rtf / open-loop runner rtf).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def _timed(fn, repeats: int) -> tuple[float, float]:
    """(best wall s, best CPU s) of fn() over repeats."""
    w, c = [], []
    for _ in range(max(1, repeats)):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        w.append(time.perf_counter() - t0)
        c.append(time.process_time() - c0)
    return min(w), min(c)


def gym_main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap bench gym', description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, default=2.0, help='simulated seconds per episode')
    ap.add_argument('--envs', type=int, default=16, help='environments in the vector envs')
    ap.add_argument('--repeats', type=int, default=3, help='timing repeats (each figure: the best)')
    args = ap.parse_args(argv)
    if args.duration <= 0.0 or args.envs < 1:
        print(f'flap bench gym: --duration {args.duration} / --envs {args.envs}: need a positive duration and at '
              f'least one env. Fix: e.g. --duration 2 --envs 4', file=sys.stderr)
        return 2
    import gymnasium

    from flap_msgs_py.contract import ACTUATOR_JOINTS
    from flap_sim.gym import FlapEnv
    from flap_sim.gym_vector import BatchFlapVectorEnv
    from flap_tools.runner import run_scenario
    env = FlapEnv(duration_s=args.duration)
    sc = env.scenario.with_(duration_s=args.duration)
    closed = sc.with_(attitude_controller='tau3', trajectory_controller='u_t1')
    hover = np.zeros(4, dtype=np.float32)
    hover[ACTUATOR_JOINTS.index('flap_frequency')] = env.robot.f_hover_hz
    counts = {}

    def episode():                                 # reset timed apart: the figures are of stepping
        t0 = time.perf_counter()
        env.reset(seed=1)
        counts.setdefault('reset', []).append(time.perf_counter() - t0)
        n = 0
        w0, c0 = time.perf_counter(), time.process_time()
        while True:
            _obs, _r, term, trunc, _info = env.step(hover)
            n += 1
            if term or trunc:
                break
        w, c = time.perf_counter() - w0, time.process_time() - c0
        counts['steps'], counts['sim_s'] = n, env.sim.time_s
        counts['env_w'], counts['env_c'] = min(w, counts.get('env_w', w)), min(c, counts.get('env_c', c))

    def runner(scenario, key):
        def go():
            counts[key] = run_scenario(scenario, out_dir=None).sim_time_s
        return go

    sync = gymnasium.vector.SyncVectorEnv([lambda: FlapEnv(duration_s=args.duration) for _ in range(args.envs)])
    batched = BatchFlapVectorEnv(args.envs, duration_s=args.duration)
    act = np.tile(hover, (args.envs, 1))

    def vector(venv, key):
        def go():                                  # reset timed apart, like the single env's
            venv.reset(seed=list(range(1, args.envs + 1)))
            n = 0
            w0, c0 = time.perf_counter(), time.process_time()
            while True:
                _obs, _r, term, trunc, _info = venv.step(act)
                n += 1
                if (term | trunc).any():
                    break
            w, c = time.perf_counter() - w0, time.process_time() - c0
            counts[key + '_steps'] = n
            counts[key + '_w'] = min(w, counts.get(key + '_w', w))
            counts[key + '_c'] = min(c, counts.get(key + '_c', c))
        return go

    for fn in (episode, runner(sc.with_(duration_s=0.1), 'warm'), runner(closed.with_(duration_s=0.1), 'warm'),
               vector(sync, 'sync'), vector(batched, 'batch')):
        fn()                                       # warm-up: numba caches, message types, entry points
    for key in ('env_w', 'env_c', 'reset', 'sync_w', 'sync_c', 'batch_w', 'batch_c'):
        counts.pop(key)
    _timed(episode, args.repeats)
    w_env, c_env = counts['env_w'], counts['env_c']
    w_run, c_run = _timed(runner(sc, 'open_s'), args.repeats)
    w_cl, c_cl = _timed(runner(closed, 'closed_s'), args.repeats)
    _timed(vector(sync, 'sync'), args.repeats)
    _timed(vector(batched, 'batch'), args.repeats)
    sync.close()
    sim_s, steps, per = counts['sim_s'], counts['steps'], env.steps_per_action
    vec = {k: (counts[k + '_steps'] * env.control_period_s, counts[k + '_w'], counts[k + '_c']) for k in ('sync', 'batch')}
    open_s, closed_s = counts['open_s'], counts['closed_s']
    env_rtf, env_cpu, run_cpu, cl_cpu = sim_s / w_env, sim_s / c_env, open_s / c_run, closed_s / c_cl
    print(f'flap bench gym: flap_sim/Hover-v0 (scenario {env.scenario.name}), {sim_s:g} s episodes, one env step = '
          f'{env.control_period_s * 1e3:g} ms = {per} simulator steps; best of {max(1, args.repeats)}; '
          f'load average {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)')
    print(f'env.reset (a new Simulator): {min(counts["reset"]) * 1e3:.0f} ms')
    print(f'{"case":<44} {"steps/s":>9} {"rtf wall":>9} {"rtf CPU":>8}')
    rows = [('env, hover action', steps / w_env, sim_s / w_env, sim_s / c_env),
            ('embedded runner, open loop, no bag', None, open_s / w_run, open_s / c_run),
            ('embedded runner, ControlStack, no bag', None, closed_s / w_cl, closed_s / c_cl),
            (f'SyncVectorEnv x{args.envs} (steps/s of all, rtf per env)',
             vec['sync'][0] / env.control_period_s * args.envs / vec['sync'][1], vec['sync'][0] / vec['sync'][1],
             vec['sync'][0] / vec['sync'][2]),
            (f'BatchFlapVectorEnv x{args.envs} (the same)',
             vec['batch'][0] / env.control_period_s * args.envs / vec['batch'][1], vec['batch'][0] / vec['batch'][1],
             vec['batch'][0] / vec['batch'][2])]
    for label, sps, rw, rc in rows:
        print(f'{label:<44} {"" if sps is None else f"{sps:9.0f}":>9} {rw:9.2f} {rc:8.2f}')
    print(f'rtf env / open-loop runner: {env_rtf / (open_s / w_run):.2f}x (wall), {env_cpu / run_cpu:.2f}x (CPU); '
          f'env / closed-loop runner: {env_cpu / cl_cpu:.2f}x (CPU)')
    print(f'BatchFlapVectorEnv / SyncVectorEnv, CPU per step: {vec["batch"][2] / vec["sync"][2]:.2f}')
    print(f'gym_rtf={env_rtf:.2f} gym_rtf_cpu={env_cpu:.2f} runner_rtf_cpu={run_cpu:.2f} '
          f'ratio_gym_runner={env_cpu / run_cpu:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(gym_main())
