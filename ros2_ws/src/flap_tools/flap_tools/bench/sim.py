"""Benchmarks of flap_sim: `flap bench aero` (aero_main) and `flap bench sim` (sim_main, the simulator's).

aero_main times the blade-element evaluation of the authors' whole robot (4 wings x 40 strips +
vertical and horizontal tail x 20 strips = 200 strips) per robot-step: one robot per call, and 64
robots per call. Baseline measured in the same run: the plain numpy reference kernel
(flap_sim.aero.blade_element), same inputs. Kinematics: one flapping cycle (15 Hz, pi/4
peak-to-peak, passive-like pitch, X-wing pairs mirrored) sampled at 1 ms, tails at rest, body still.
Figures are the best of --repeats timing runs (the median is printed beside them); every repeat
times all cases in turn, so load changes on a shared machine touch them alike. The last line
is machine-readable:
    aero_us_per_robot_step=<float> batched64_us_per_robot_step=<float>
for the per-step coupling the simulator runs (AeroSystem.force_and_moment: every strip evaluated,
per-surface force and moment returned, per-strip arrays not stored); the line before it gives the
same with every per-strip output stored (the observation path). The load average is printed
because the machine may be shared.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

from flap_tools.bench.report import key_values


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def robot_kinematics(system, n_steps: int, freq_hz: float = 15.0, batch: int | None = None, jitter: float = 0.0,
                     seed: int = 0):
    """n_steps kinematics buffers (system.new_kinematics) of the authors' robot layout over one stroke."""
    rng = np.random.default_rng(seed)
    out = []
    w = 2 * math.pi * freq_hz
    amp = math.pi / 4
    hinge = np.array([-0.00773, 0.0, 0.0975])
    for k in range(n_steps):
        th = w * k * 1e-3
        kin = system.new_kinematics(batch)
        lead = () if batch is None else (batch,)
        phi = amp / 2 * math.sin(th) + amp / 2
        phi_dot = amp / 2 * w * math.cos(th)
        phi_ddot = -amp / 2 * w * w * math.sin(th)
        for s, (side, link) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
            p = link * phi
            pd, pdd = link * phi_dot, link * phi_ddot
            pitch = -math.copysign(math.radians(35), pd * side)
            R_w = _rot(2, p + (0 if side > 0 else math.pi)) @ _rot(0, math.pi / 2) @ _rot(0, pitch)
            omega = np.array([0.0, 0.0, pd])
            kin.R[..., s, :, :] = R_w
            kin.origin[..., s, :] = hinge
            kin.omega[..., s, :] = omega
            kin.omega_dot[..., s, :] = [0.0, 0.0, pdd]
        kin.R[..., 4, :, :] = _rot(1, -math.pi / 2)          # vertical tail, span down
        kin.origin[..., 4, :] = [-0.01318, 0.0, -0.15346]
        kin.R[..., 5, :, :] = _rot(0, math.pi / 2)           # horizontal tail
        kin.origin[..., 5, :] = [-0.0105, 0.0, -0.1535]
        kin.free_flow[...] = [0.0, 0.0, -1.5]                # some flow everywhere (induced / wind)
        if jitter:
            kin.v[...] += rng.normal(scale=jitter, size=lead + kin.v.shape[len(lead):])
        out.append(kin)
    return out


def _time_cases(cases: dict, repeats: int) -> tuple[dict, dict]:
    """cases: name -> (fn, items, loops, per). Each repeat times every case once, round robin, so a
    change of machine load touches all cases alike. Returns (best, median) us per call / per."""
    for fn, items, _, _ in cases.values():
        for it in items[:3]:
            fn(it)
    runs: dict = {k: [] for k in cases}
    for _ in range(repeats):
        for key, (fn, items, loops, per) in cases.items():
            n = len(items)
            t0 = time.perf_counter()
            for j in range(loops):
                fn(items[j % n])
            runs[key].append((time.perf_counter() - t0) / loops * 1e6 / per)
    return ({k: min(v) for k, v in runs.items()}, {k: statistics.median(v) for k, v in runs.items()})


def aero_main(argv: list[str] | None = None) -> int:
    """`flap bench aero [--repeats N] [--batch B] [--quick]`."""
    ap = argparse.ArgumentParser(prog='flap bench aero', description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeats', type=int, default=9, help='timing repeats (best reported, median shown)')
    ap.add_argument('--batch', type=int, default=64, help='robots per call in the batched case')
    ap.add_argument('--quick', action='store_true', help='fewer loops (a smoke run)')
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    from flap_sim.aero import AeroSystem, load_aero_params, load_authors_surface
    from flap_sim.aero import kernel as _kernel  # noqa: F401  (loads or compiles the numba kernel)
    t_import = time.perf_counter() - t0
    params = load_aero_params()
    wing = load_authors_surface('wing')
    surfaces = [wing] * 4 + [load_authors_surface('tail_vertical'), load_authors_surface('tail_horizontal')]
    n_strips = sum(s.n_strips for s in surfaces)
    fast = AeroSystem(surfaces, params, reuse_buffers=True)
    ref = AeroSystem(surfaces, params, backend='numpy')
    B = args.batch
    single = robot_kinematics(fast, 67)
    batched = robot_kinematics(fast, 8, batch=B, jitter=0.05)
    single_ref = robot_kinematics(ref, 67)
    batched_ref = robot_kinematics(ref, 2, batch=B, jitter=0.05)
    t0 = time.perf_counter()
    fast.evaluate(single[0])
    t_first = time.perf_counter() - t0
    # agreement of the two kernels on the benchmark inputs
    a, b = fast.evaluate(single[5]).copy(), ref.evaluate(single_ref[5])
    diff = max(float(np.max(np.abs(a.force - b.force)) / np.max(np.abs(b.force))),
               float(np.max(np.abs(a.moment_point - b.moment_point)) / np.max(np.abs(b.moment_point))))
    q = 0.2 if args.quick else 1.0
    loops1, loopsB = max(50, int(3000 * q)), max(5, int(60 * q))
    fresh = AeroSystem(surfaces, params)            # allocating a new result per call
    res, med = _time_cases({
        'numpy_single': (ref.evaluate, single_ref, max(10, int(150 * q)), 1),
        'numpy_batched': (ref.evaluate, batched_ref, max(2, int(8 * q)), B),
        'single': (fast.evaluate, single, loops1, 1),
        'single_alloc': (fresh.evaluate, robot_kinematics(fresh, 67), loops1, 1),
        'single_totals': (fast.force_and_moment, single, loops1, 1),
        'batched': (fast.evaluate, batched, loopsB, B),
        'batched_totals': (fast.force_and_moment, batched, loopsB, B),
    }, args.repeats)

    print('flap bench aero: blade elements of the authors\' robot, 4 wings x 40 + 2 tails x 20 = '
          f'{n_strips} strips, coefficients {params.coefficient_model}, strip_velocity {params.strip_velocity}')
    print(f'numba kernel: import (load/compile) {t_import:.3f} s, first call {t_first * 1e3:.2f} ms; '
          f'numba vs numpy max relative difference {diff:.2e}')
    print(f'{"case":<46} {"us/robot-step":>14} {"ns/strip":>9} {"median us":>10}')
    rows = [('numpy reference, 1 robot/call (baseline)', 'numpy_single'),
            (f'numpy reference, {B} robots/call', 'numpy_batched'),
            ('numba, 1 robot/call, all per-strip outputs', 'single'),
            ('numba, 1 robot/call, new result arrays', 'single_alloc'),
            ('numba, 1 robot/call, totals only', 'single_totals'),
            (f'numba, {B} robots/call, all per-strip outputs', 'batched'),
            (f'numba, {B} robots/call, totals only', 'batched_totals')]
    for label, key in rows:
        print(f'{label:<46} {res[key]:>14.2f} {res[key] * 1e3 / n_strips:>9.1f} {med[key]:>10.2f}')
    print(f'speed-up numba vs numpy reference (same inputs, all outputs): single {res["numpy_single"] / res["single"]:.0f}x, '
          f'batched {res["numpy_batched"] / res["batched"]:.0f}x')
    print(f'batched x{B} vs single, per robot: totals {res["single_totals"] / res["batched_totals"]:.2f}x less, '
          f'with per-strip outputs {res["single"] / res["batched"]:.2f}x less')
    print(f'machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} (1 min) during the run')
    print('with per-strip outputs: ' + key_values(('aero_us_per_robot_step', res['single'], '.3f'),
                                                  (f'batched{B}_us_per_robot_step', res['batched'], '.3f')))
    print(key_values(('aero_us_per_robot_step', res['single_totals'], '.3f'),
                     (f'batched{B}_us_per_robot_step', res['batched_totals'], '.3f')))
    return 0


if __name__ == '__main__':
    sys.exit(aero_main())


# ---------------------------------------------------------------- flap bench sim
class _TimedController:
    """A controller wrapper that adds the wall time of its calls to `seconds` (the control stack's
    own share of a runner step)."""

    def __init__(self, inner):
        self.inner, self.seconds = inner, 0.0

    def _timed(self, fn, *args):
        t0 = time.perf_counter()
        try:
            return fn(*args)
        finally:
            self.seconds += time.perf_counter() - t0

    def on_imu(self, t_ns, msg):
        return self._timed(self.inner.on_imu, t_ns, msg)

    def on_pose(self, t_ns, msg):
        return self._timed(self.inner.on_pose, t_ns, msg)

    def on_imu_sample(self, t_ns, *sample):
        return self._timed(self.inner.on_imu_sample, t_ns, *sample)

    def on_pose_sample(self, t_ns, *sample):
        return self._timed(self.inner.on_pose_sample, t_ns, *sample)

    def on_tick(self, t_ns):
        return self._timed(self.inner.on_tick, t_ns)


def _kernel_loop(n, args):
    import numba

    from flap_sim.aero.kernel import blade_elements
    global _KERNEL_LOOP
    if _KERNEL_LOOP is None:
        @numba.njit(cache=True)
        def loop(n, a):
            for _ in range(n):
                blade_elements(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9])
        _KERNEL_LOOP = loop
    _KERNEL_LOOP(n, args)


_KERNEL_LOOP = None


def _cpu() -> tuple[float, float]:
    """(CPU s of this process, CPU s of its ended children): the runner's own cost and its bag
    writer process's."""
    import resource
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time(), ch.ru_utime + ch.ru_stime


def sim_main(argv: list[str] | None = None) -> int:
    """`flap bench sim [--duration S] [--closed-loop] [--repeats N]`: real-time factor of the embedded runner with
    the full robot and its per-step cost split, against bare MuJoCo on the same model (no aero)
    measured in the same run: mj_step, and the mj_step1 + mj_step2 + mj_rnePostConstraint per substep
    that the simulator's compiled step calls. The blade-element kernel alone (substeps x one
    totals-only evaluation of the simulator's surfaces) is timed too. Before the timed runs one short
    run of each kind warms the caches (numba, message types, the bag writer's first writes), so the
    figures are the steady state of a long run; each figure is the best of --repeats (default 3)
    rounds of all the measurements (the machine may be shared). Last line: `rtf_open_loop=<x> step_us=<us>
    mj_step_us=<us>` (or `rtf_closed_loop=<x>` with --closed-loop)."""
    import tempfile

    import mujoco

    from flap_tools.runner import make_controller, run_scenario
    from flap_sim.scenario import load_scenario
    from flap_sim.simulator import Simulator
    ap = argparse.ArgumentParser(prog='flap bench sim')
    ap.add_argument('--duration', type=float, default=2.0, help='simulated seconds per run')
    ap.add_argument('--scenario', default=None, help='default: hover_open_loop (hover with --closed-loop)')
    ap.add_argument('--closed-loop', action='store_true', help='with the ControlStack (scenario needs controllers)')
    ap.add_argument('--repeats', type=int, default=3, help='timing repeats (each figure: the best)')
    ap.add_argument('--robots', nargs='?', const='1,4,16,64', default=None,
                    help='robot counts (default 1,4,16,64): many robots in one process (flap_tools.bench.scale)')
    ap.add_argument('--strips', nargs='?', const='20,40,80,160,320', default=None,
                    help='with --robots: cost-growth table over strips per surface (default 20,40,80,160,320)')
    ap.add_argument('--robot-steps', type=float, default=200, help='with --robots: 1 ms steps per robot and measurement')
    args = ap.parse_args(argv)
    if args.robots is not None:
        from flap_tools.bench.scale import scale_main
        return scale_main(args)
    sc = load_scenario(args.scenario or ('hover' if args.closed_loop else 'hover_open_loop'), duration_s=args.duration)
    if args.closed_loop and not sc.closed_loop:
        print(f'flap bench sim --closed-loop: scenario {sc.name} names no controllers', file=sys.stderr)
        return 2
    run_sc = sc if args.closed_loop else sc.with_(attitude_controller='', trajectory_controller='')
    warm = Simulator(scenario=sc.with_(duration_s=0.01))        # compiles / loads the numba caches
    warm.run(10)
    with tempfile.TemporaryDirectory() as tmp:                  # message types, bag writer, controller
        run_scenario(run_sc.with_(duration_s=min(0.25, args.duration)), out_dir=tmp)
    best: dict = {}

    def keep(key, us):
        best.setdefault(key, []).append(us)

    for _rep in range(max(1, args.repeats)):                    # best of the repeats (shared machine)
        # bare MuJoCo: the same model, no aero, same substeps
        # (without aero the robot falls: back to the start state every 0.1 s, so that a run with the
        # ground on times flight, not the robot lying on the ground)
        for key, calls in (('mj', (mujoco.mj_step,)),
                           ('mj3', (mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_rnePostConstraint))):
            sim = Simulator(scenario=sc)
            m, d = sim.model, sim.data
            q0, v0 = d.qpos.copy(), d.qvel.copy()
            per = 100 * sim.substeps
            t_all = 0.0
            for k0 in range(0, sim.n_steps * sim.substeps, per):
                d.qpos[:], d.qvel[:] = q0, v0
                mujoco.mj_forward(m, d)
                t0 = time.perf_counter()
                for _ in range(per):
                    for f in calls:
                        f(m, d)
                t_all += time.perf_counter() - t0
            keep(key, t_all / sim.n_steps * 1e6)              # per simulator step (all substeps)
        # the blade-element kernel alone, as the simulator calls it (totals only)
        sim = Simulator(scenario=sc)
        sim.run(5)
        kargs, _res = sim.aero_system.kernel_call(sim.kinematics, per_strip=False)
        reps = max(200, sim.n_steps // 2) * sim.substeps
        _kernel_loop(1, kargs)
        t0 = time.perf_counter()
        _kernel_loop(reps, kargs)                              # from compiled code: no call overhead
        keep('aero', (time.perf_counter() - t0) / reps * sim.substeps * 1e6)
        # the simulator alone (physics + aero + sensors), no messages; then the same with the split timed
        sim = Simulator(scenario=sc)
        t0 = time.perf_counter()
        sim.run(sim.n_steps)
        keep('core', (time.perf_counter() - t0) / max(sim.step_count, 1) * 1e6)
        timed = Simulator(scenario=sc)
        split = timed.enable_timing()
        timed.run(timed.n_steps)
        nst = max(split['steps'], 1)
        for k in ('compiled', 'mujoco', 'aero', 'drives', 'wake', 'sensors'):
            keep('split_' + k, split[k] / nst * 1e6)
        # the embedded runner with messages and the bag
        ctl = None
        with tempfile.TemporaryDirectory() as tmp:
            if args.closed_loop:
                ctl = _TimedController(make_controller(sc, sim.robot.source))
            c0 = _cpu()
            r = run_scenario(run_sc, out_dir=tmp, controller=ctl)
            c1 = _cpu()
        keep('cpu_main', (c1[0] - c0[0]) / max(r.steps, 1) * 1e6)
        keep('cpu_child', (c1[1] - c0[1]) / max(r.steps, 1) * 1e6)
        keep('ctl', ctl.seconds / max(r.steps, 1) * 1e6 if ctl is not None else 0.0)
        if 'res' not in best or r.wall_time_s < best['res'].wall_time_s:
            best['res'] = r
        # the same run with the bag written in this process (BagWriter): the background writer's gain
        with tempfile.TemporaryDirectory() as tmp:
            ctl2 = make_controller(sc, sim.robot.source) if args.closed_loop else None
            c0 = _cpu()
            r2 = run_scenario(run_sc, out_dir=tmp, controller=ctl2, bag_in_process=True)
            c1 = _cpu()
        keep('inproc', r2.wall_time_s / max(r2.steps, 1) * 1e6)
        keep('cpu_inproc', (c1[0] - c0[0]) / max(r2.steps, 1) * 1e6)
    res = best.pop('res')
    b = {k: min(v) for k, v in best.items()}
    mj_us, mj3_us, aero_us, core_us, ctl_us = b['mj'], b['mj3'], b['aero'], b['core'], b['ctl']
    split = {k: b['split_' + k] for k in ('compiled', 'mujoco', 'aero', 'drives', 'wake', 'sensors')}
    step_us = res.wall_time_s / max(res.steps, 1) * 1e6
    print(f'scenario {sc.name}: {res.steps} steps of {sim.dt_s * 1e3:g} ms ({sim.substeps} MuJoCo substeps each), '
          f'end {res.end_reason}, {res.messages} messages; best of {max(1, args.repeats)} repeats, '
          f'load average {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)')
    print(f'bare mj_step (same model, no aero), per simulator step: {mj_us:8.1f} us '
          f'({sim.substeps} x {mj_us / sim.substeps:.1f} us)')
    print(f'bare mj_step1 + mj_step2 + mj_rnePostConstraint:     {mj3_us:8.1f} us')
    print(f'blade-element kernel alone ({sim.substeps} x totals):        {aero_us:8.1f} us')
    print(f'simulator step (physics + aero + sensors):           {core_us:8.1f} us')
    parts = [k for k in ('compiled', 'mujoco', 'aero', 'drives', 'wake', 'sensors') if split[k] > 0.0]
    print('  split of a timed simulator step (us): ' + ', '.join(f'{k} {split[k]:.1f}' for k in parts))
    if split['compiled'] > 0.0:
        glue = split['compiled'] - mj3_us - aero_us
        print(f'  compiled step minus bare MuJoCo and kernel (drives, kinematics, wrenches, wake, calls): {glue:.1f} us')
    print(f'runner step (+ messages, bag{", controllers" if args.closed_loop else ""}):            {step_us:8.1f} us')
    if args.closed_loop:
        print(f'  controllers (ControlStack on_imu/on_pose/on_tick) per step: {ctl_us:.1f} us')
    print(f'  messages + bag per step: {step_us - core_us - ctl_us:.1f} us')
    inproc_us = b['inproc']
    print(f'runner step with the bag written in this process (BagWriter): {inproc_us:8.1f} us '
          f'(messages + bag {inproc_us - core_us - ctl_us:.1f} us; x{1e6 / inproc_us * sim.dt_s:.2f} real time)')
    print(f'CPU per step: runner {b["cpu_main"]:.1f} us + bag writer process {b["cpu_child"]:.1f} us; '
          f'with the bag in this process {b["cpu_inproc"]:.1f} us (CPU time depends less on other load)')
    ratio = step_us / mj_us
    print(f'ratio runner / bare mj_step: {ratio:.1f}')
    goal = 20.0 if args.closed_loop else 40.0
    print(f'goals: real-time factor >= {goal:g} (x{res.rtf:.2f}: {"met" if res.rtf >= goal else "not met"}), '
          f'runner <= 5 x bare mj_step ({ratio:.1f}: {"met" if ratio <= 5.0 else "not met"})')
    if args.closed_loop:
        print(f'rtf_closed_loop={res.rtf:.3f}')
    else:
        print(f'rtf_open_loop={res.rtf:.3f} step_us={step_us:.1f} mj_step_us={mj_us:.1f}')
    return 0
