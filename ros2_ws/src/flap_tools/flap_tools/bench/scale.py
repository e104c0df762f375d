"""`flap bench sim --robots 1,4,16,64 [--strips 20,40,80,160,320]`: many robots in one process.

Per robot count N it times, in the same run and per robot and 1 ms step (best of --repeats):
- N Simulators, each stepped by Simulator.step() in turn (the per-robot baseline);
- flap_sim.batch.BatchSimulator of the same N robots (one compiled call for all);
- bare MuJoCo (mj_step1 + mj_step2 + mj_rnePostConstraint per substep, no aero) in three layouts:
  N MjData with a model each (the Simulators'), N MjData on one shared MjModel, and one MjModel
  holding N robots (MjSpec.attach) with one MjData;
and prints the ratio of each against its own N = 1 figure. Then the cost-growth table: the batch's
cost per robot step against strips per surface (every surface resampled to that count) and robots.
Wall time and process CPU time are both printed (the machine may be shared: CPU time depends less
on the other load). Last line: `batch_us_per_robot_step_N1=.. batch_us_per_robot_step_N<max>=.. ratio=..`.
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time


def _counts(text: str) -> list[int] | None:
    """'1,4,16' -> [1, 4, 16]; None when it is not a list of positive integers."""
    try:
        out = [int(x) for x in text.split(',') if x.strip()]
    except ValueError:
        return None
    return out if out and all(n >= 1 for n in out) else None


def _timed(fn, repeats: int) -> tuple[float, float]:
    """(best wall s, best CPU s) of fn() over repeats."""
    wall, cpu = [], []
    for _ in range(max(1, repeats)):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def _sims(sc, robot, settings, n: int):
    from flap_sim.simulator import Simulator
    return [Simulator(robot=robot, scenario=sc, seed=sc.seed + i, settings=settings) for i in range(n)]


def _multi_model(robot, n: int):
    """One MjModel holding n copies of the robot (MjSpec.attach, 1 m apart, no ground)."""
    import mujoco

    from flap_sim.robot import build_spec
    parent = mujoco.MjSpec()
    parent.compiler.degree = False
    first = build_spec(robot, ground=False, visual=False)
    parent.option.timestep, parent.option.integrator = first.option.timestep, first.option.integrator
    for i in range(n):
        frame = parent.worldbody.add_frame(pos=[float(i), 0.0, 0.0])
        parent.attach(first if i == 0 else build_spec(robot, ground=False, visual=False), frame=frame, prefix=f'r{i}_')
    return parent.compile()


def _robots_row(sc, robot, settings, n: int, steps: int, repeats: int) -> dict:
    """us per robot step: singles, batch, bare MuJoCo (own models, shared model); wall and CPU."""
    import mujoco

    from flap_sim.batch import BatchSimulator
    out = {}
    state = {}

    def fresh():                  # new robots, two steps each (each Simulator's first call binds its entry point)
        state['sims'] = _sims(sc, robot, settings, n)
        for s in state['sims']:
            s.run(2)
        state['batch'] = BatchSimulator(_sims(sc, robot, settings, n))
        state['batch'].run(2)

    def singles():
        sims = state['sims']
        for _ in range(steps):
            for s in sims:
                s.step()

    def batch():
        state['batch'].run(steps)

    def per(t):
        return t / (steps * n) * 1e6

    for key, fn in (('single', singles), ('batch', batch)):
        w, c = [], []
        for _ in range(max(1, repeats)):
            fresh()
            wall, cpu = _timed(fn, 1)
            w.append(wall)
            c.append(cpu)
        out[key] = (per(min(w)), per(min(c)))
    # bare MuJoCo: the robot's model without aero (it falls: reset to the start state every 50 steps)
    base = state['sims'][0]
    sub = base.substeps
    calls = (mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_rnePostConstraint)
    own = [(s.model, s.data) for s in state['sims']]
    shared_model = base.model
    shared = [(shared_model, mujoco.MjData(shared_model)) for _ in range(n)]
    q0, v0 = base.data.qpos.copy(), base.data.qvel.copy()

    def bare(pairs):
        def go():
            for k in range(steps):
                if k % 50 == 0:
                    for m, d in pairs:
                        d.qpos[:], d.qvel[:] = q0, v0
                        mujoco.mj_forward(m, d)
                for m, d in pairs:
                    for _ in range(sub):
                        for f in calls:
                            f(m, d)
        return go

    for key, pairs in (('mj_own', own), ('mj_shared', shared)):
        wall, cpu = _timed(bare(pairs), repeats)
        out[key] = (per(wall), per(cpu))
    mm = _multi_model(robot, n)
    md = mujoco.MjData(mm)

    def multi():
        for k in range(steps):
            if k % 50 == 0:
                mujoco.mj_resetData(mm, md)
                mujoco.mj_forward(mm, md)
            for _ in range(sub):
                for f in calls:
                    f(mm, md)

    wall, cpu = _timed(multi, repeats)
    out['mj_multi'] = (per(wall), per(cpu))
    return out


def _growth(sc, robot, settings, strips: list[int], robots: list[int], steps: int, repeats: int) -> dict:
    """{(strips per surface, N): (wall us, CPU us) per robot step} of the batch."""
    from flap_sim.batch import BatchSimulator
    table = {}
    for k in strips:
        rb = dataclasses.replace(robot, surfaces=tuple(dataclasses.replace(s, n_strips=k) for s in robot.surfaces))
        for n in robots:
            w, c = [], []
            for _ in range(max(1, repeats)):
                b = BatchSimulator(_sims(sc, rb, settings, n))
                b.run(2)
                wall, cpu = _timed(lambda: b.run(steps), 1)
                w.append(wall)
                c.append(cpu)
            table[(k, n)] = (min(w) / (steps * n) * 1e6, min(c) / (steps * n) * 1e6)
    return table


def scale_main(args) -> int:
    """Run the robots table and the cost-growth table (module docstring); args: sim_main's namespace."""
    from flap_sim.batch import BatchSimulator
    from flap_sim.robot import load_robot
    from flap_sim.scenario import load_scenario, load_sim_settings
    robots = _counts(args.robots)
    strips = _counts(args.strips) if args.strips else []
    for flag, text, got in (('--robots', args.robots, robots), ('--strips', args.strips, strips)):
        if got is None:
            print(f'flap bench sim: {flag} {text!r}: expected positive integers separated by commas, '
                  f'e.g. 1,4,16,64. Fix: give a list like that', file=sys.stderr)
            return 2
    sc = load_scenario(args.scenario or 'hover_open_loop')
    sc = sc.with_(attitude_controller='', trajectory_controller='')
    robot = load_robot(sc.raw['robot'])
    settings = load_sim_settings(scenario=sc)
    BatchSimulator(_sims(sc, robot, settings, 2)).run(2)          # loads / compiles the numba caches
    steps = max(10, int(round(args.robot_steps)))
    print(f'flap bench sim --robots: scenario {sc.name}, {steps} steps of 1 ms per robot and measurement, '
          f'best of {max(1, args.repeats)}; load average {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)')
    print('us per robot step (wall / CPU); ratio = the figure over its own N = 1 figure')
    head = (f'{"N":>4} {"Simulator.step":>16} {"ratio":>6} {"BatchSimulator":>16} {"ratio":>6} '
            f'{"batch/single":>12} {"MuJoCo own model":>17} {"MuJoCo shared":>15} {"MuJoCo N in 1":>15}')
    print(head)
    rows = {}
    for n in robots:
        r = rows[n] = _robots_row(sc, robot, settings, n, steps, args.repeats)
        r1 = rows[robots[0]]
        print(f'{n:>4} {r["single"][0]:>8.1f} /{r["single"][1]:>6.1f} {r["single"][1] / r1["single"][1]:>6.2f} '
              f'{r["batch"][0]:>8.1f} /{r["batch"][1]:>6.1f} {r["batch"][1] / r1["batch"][1]:>6.2f} '
              f'{r["batch"][1] / r["single"][1]:>12.2f} {r["mj_own"][0]:>8.1f} /{r["mj_own"][1]:>6.1f} '
              f'{r["mj_shared"][0]:>7.1f} /{r["mj_shared"][1]:>6.1f} {r["mj_multi"][0]:>7.1f} /{r["mj_multi"][1]:>6.1f}')
    if strips:
        gsteps = max(5, steps // 4)
        print(f'\ncost growth: BatchSimulator CPU us per robot step, {gsteps} steps, strips per surface '
              f'(x {len(robot.surfaces)} surfaces) against robots')
        table = _growth(sc, robot, settings, strips, robots, gsteps, args.repeats)
        print(f'{"strips":>7} ' + ' '.join(f'{"N=" + str(n):>9}' for n in robots) + f' {"vs 1st row":>11}')
        for k in strips:
            cells = [table[(k, n)][1] for n in robots]
            print(f'{k:>7} ' + ' '.join(f'{c:>9.1f}' for c in cells)
                  + f' {table[(k, robots[0])][1] / table[(strips[0], robots[0])][1]:>10.2f}x')
    lo, hi = rows[robots[0]]['batch'][1], rows[robots[-1]]['batch'][1]
    print(f'batch_us_per_robot_step_N{robots[0]}={lo:.1f} batch_us_per_robot_step_N{robots[-1]}={hi:.1f} '
          f'ratio={hi / lo:.3f}')
    return 0
