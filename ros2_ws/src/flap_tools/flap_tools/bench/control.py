"""`flap bench control`: the controller comparison tables (`flap bench ros`: flap_tools.bench.ros).

    flap bench control --out runs/bench_control [--jobs 2] [--no-plots] [--duration-scale 1.0]

bench control runs, in the embedded runner (flap_tools.runner.run_scenario, no DDS, no bag), the 6
attitude tasks x 3 attitude controllers (tau1, tau2, tau3) and the 4 position tasks x 3 trajectory
controllers (u_t1, u_t2, u_t3, with tau3 inside), in parallel over the cores with a progress bar, plus
task (a) with tau3 with and without the rate filter. Scored against the simulator's ground truth
(sampled at every control tick): Psi(R, R_d) for attitude tasks, |p_d - p| for position tasks, MAX
and RMS over the steady-state window of flap_tools.analysis.metrics.steady_state_window (its rule is
printed and saved). A run that ends before its duration (ground contact, runaway, NaN) has
finished = false and the printed table names the reason: a lost robot is shown, not hidden. Writes
DIR/attitude_table.csv and DIR/trajectory_table.csv (task,controller,max,rms,finished), DIR/runs.csv
(every run with its window, end reason, wall time and real-time factor), DIR/filter_comparison.csv,
DIR/plots/<task>_<controller>.png (ZYX Euler + Psi, or path vs desired + |e_p|) and prints, last,
`wall_s=<float>`.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flap_msgs_py import contract as C
from flap_tools.bench.report import fmt

ATTITUDE_CONTROLLERS = ('tau1', 'tau2', 'tau3')
TRAJECTORY_CONTROLLERS = ('u_t1', 'u_t2', 'u_t3')
# Publication rates the benchmark turns off: it scores against the simulator's state directly, and
# building messages nobody reads would be most of the cost.
QUIET_PUBLISH = {k: 0.0 for k in ('clock', 'joint_states', 'aero_wrench', 'aero_elements', 'aero_markers',
                                  'induced_velocity', 'ground_truth', 'status', 'tf')}


@dataclass
class BenchRun:
    """One benchmark run: a task, its controllers, the rate filter switch and the scenario keys."""

    task: str
    kind: str                       # 'attitude' | 'position'
    attitude_controller: str
    trajectory_controller: str = ''
    use_rate_filter: bool = True
    duration_s: float = 12.0
    seed: int = 1
    group: str = 'table'            # 'table' | 'filter'
    overrides: dict = field(default_factory=dict)   # {node: {param: value}} on top of config/control.yaml
    seed_in_label: bool = False     # several seeds in one bench: labels end in _s<seed>
    robot: str = 'default'          # robot config name or path

    @property
    def label(self) -> str:
        ctl = self.trajectory_controller if self.kind == 'position' else self.attitude_controller
        extra = '' if self.use_rate_filter else '_nofilter'
        return f'{self.task}_{ctl}{extra}' + (f'_s{self.seed}' if self.seed_in_label else '')

    def scenario(self) -> dict:
        """The scenario mapping (flap_sim.scenario schema) of this run."""
        return {'name': self.label, 'description': 'flap bench control run', 'robot': self.robot,
                'duration': self.duration_s, 'seed': self.seed, 'pacing': 'free',
                'ground': {'enabled': self.kind == 'position', 'end_on_contact': True},
                'sensor_noise': True, 'start': {'position': [0.0, 0.0, 1.5], 'rpy': [0.0, 0.0, 0.0]},
                'task': self.task, 'attitude_controller': self.attitude_controller,
                'trajectory_controller': self.trajectory_controller, 'publish': dict(QUIET_PUBLISH)}


@dataclass
class RunOutcome:
    spec: BenchRun
    end_reason: str = ''
    end_detail: str = ''
    finished: bool = False
    sim_time_s: float = 0.0
    wall_s: float = 0.0
    max: float | None = None
    rms: float | None = None
    window_s: tuple = (math.nan, math.nan)
    window_rule: str = ''
    upsilon_torque: float | None = None
    upsilon_bias: float | None = None
    step_rms: list = field(default_factory=list)    # euler_steps tasks: Psi RMS over each step period
    error: str = ''
    series: dict = field(default_factory=dict, repr=False)


class TickRecorder:
    """Wraps a ControlStack for the runner: passes every call through and, at each control tick,
    records the simulator's true state with the setpoint and commands the tick produced."""

    def __init__(self, stack, sim):
        self.stack, self.sim = stack, sim
        self.rows: list = []
        self._R_d = np.eye(3)
        self._p_d = np.zeros(3)

    def on_imu(self, t_ns, msg):
        return self.stack.on_imu(t_ns, msg)

    def on_pose(self, t_ns, msg):
        return self._record(self.stack.on_pose(t_ns, msg))

    def on_tick(self, t_ns):
        return self._record(self.stack.on_tick(t_ns))

    def _record(self, out):
        if not out:
            return out
        from flap_control import messages as M
        tau = cmd = None
        ticked = False
        for topic, msg in out:
            if topic == C.SETPOINT_ATTITUDE.name:
                self._R_d = M.setpoint_from_msg(msg).R_d
                ticked = True
            elif topic == C.SETPOINT_POSITION.name:
                self._p_d = M.setpoint_from_msg(msg).p_d
            elif topic == C.TORQUE_COMMAND.name:
                tau = (msg.vector.x, msg.vector.y, msg.vector.z)
            elif topic == C.ACTUATOR_COMMAND.name:
                cmd = dict(zip(msg.name, msg.position))
        if ticked:
            ts = self.sim.true_state()
            cmd = cmd or {}
            self.rows.append((self.sim.time_s, ts.R.copy(), self._R_d.copy(), ts.position_m.copy(), self._p_d.copy(),
                              tau or (math.nan,) * 3,
                              [cmd.get(k, math.nan) for k in ('wing_bias_left', 'wing_bias_right', 'rudder',
                                                               'flap_frequency')]))
        return out

    def arrays(self) -> dict:
        if not self.rows:
            return {}
        t, R, Rd, p, pd, tau, cmd = zip(*self.rows)
        return {'t_s': np.array(t), 'R': np.array(R), 'R_d': np.array(Rd), 'p': np.array(p), 'p_d': np.array(pd),
                'tau': np.array(tau, dtype=float), 'cmd': np.array(cmd, dtype=float)}


def run_one(spec: BenchRun) -> RunOutcome:
    """Run one spec in this process (worker entry point)."""
    from flap_tools.runner import run_scenario
    from flap_sim.simulator import Simulator

    from flap_tools.analysis.metrics import max_rms, position_error, psi, steady_state_window, upsilon
    from flap_control.stack import ControlStack

    out = RunOutcome(spec)
    t0 = time.perf_counter()
    try:
        sim = Simulator(scenario=spec.scenario())
        stack = ControlStack.from_config(task=spec.task, attitude_controller=spec.attitude_controller,
                                         trajectory_controller=spec.trajectory_controller or None,
                                         robot=sim.robot.source, use_rate_filter=spec.use_rate_filter,
                                         overrides=spec.overrides or None)
        rec = TickRecorder(stack, sim)
        res = run_scenario(sim.scenario, simulator=sim, controller=rec, out_dir=None, log=lambda s: None)
        out.end_reason, out.end_detail, out.finished = res.end_reason, res.end_detail, bool(res.success)
        out.sim_time_s = res.sim_time_s
        a = rec.arrays()
        out.series = a
        if a:
            t = a['t_s']
            err = psi(a['R'], a['R_d']) if spec.kind == 'attitude' else position_error(a['p'], a['p_d'])
            a['err'] = err
            # a lost run is scored over what it flew (the window rule needs a span with data)
            win = steady_state_window(t, err, span=(0.0, min(spec.duration_s, float(t[-1]))))
            out.window_s, out.window_rule = (win.start_s, win.end_s), win.rule
            out.max, out.rms = max_rms(err, t, win.as_list())
            if spec.kind == 'attitude':
                out.step_rms = step_rms(spec.task, t, err)
            inside = (t >= win.start_s) & (t <= win.end_s)
            if inside.sum() > 2:
                tau, cmd = a['tau'][inside], a['cmd'][inside]
                step = float(np.median(np.diff(t)))
                out.upsilon_torque = float(np.sqrt(sum(upsilon(tau[:, i], step) ** 2 for i in range(3))))
                out.upsilon_bias = float(np.sqrt(sum(upsilon(cmd[:, i], step) ** 2 for i in range(3))))
    except Exception as exc:  # noqa: BLE001 - a failed run is reported in the table, not fatal
        import traceback
        out.error = f'{type(exc).__name__}: {exc}'
        out.end_reason = 'error'
        out.end_detail = traceback.format_exc(limit=3)
    out.wall_s = time.perf_counter() - t0
    return out


def step_rms(task: str, t: np.ndarray, err: np.ndarray) -> list:
    """Psi RMS over each step period [k T, (k + 1) T) of an euler_steps task (config/tasks.yaml), one per
    step flown in full; [] for other tasks."""
    from flap_control.tasks import load_tasks
    cfg = load_tasks().get(task, {})
    if cfg.get('profile') != 'euler_steps':
        return []
    T = float(cfg['step_period_s'])
    out = []
    for k in range(len(cfg['euler_zyx_rad'])):
        inside = (t >= k * T) & (t < (k + 1) * T)
        if inside.sum() < 2 or t[-1] < (k + 1) * T - 2.0 * float(np.median(np.diff(t))):
            break
        out.append(float(np.sqrt(np.mean(err[inside] ** 2))))
    return out


def plot_run(o: RunOutcome, path: Path) -> None:
    """ZYX Euler angles and Psi (attitude runs) or path vs desired and |e_p| (position runs)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from flap_msgs_py.conversions import euler_zyx_from_rot
    a = o.series
    if not a:
        return
    t = a['t_s']
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=o.spec.kind == 'attitude')
    lost = '' if o.finished else f'  [LOST: {o.end_reason}]'
    if o.spec.kind == 'attitude':
        e = np.array([euler_zyx_from_rot(R) for R in a['R']])
        ed = np.array([euler_zyx_from_rot(R) for R in a['R_d']])
        for i, (name, c) in enumerate(zip(('roll', 'pitch', 'yaw'), ('C0', 'C1', 'C2'))):
            axes[0].plot(t, e[:, i], c, label=name)
            axes[0].plot(t, ed[:, i], c + '--', lw=0.8)
        axes[0].set_ylabel('ZYX Euler (rad); dashed: desired')
        axes[0].legend(loc='upper right', fontsize=8)
        axes[1].plot(t, a['err'], 'k')
        axes[1].set_ylabel('Psi')
        axes[1].set_xlabel('t (s)')
    else:
        axes[0].plot(a['p_d'][:, 0], a['p_d'][:, 1], 'k--', label='desired')
        axes[0].plot(a['p'][:, 0], a['p'][:, 1], 'C0', label='flown')
        axes[0].set_xlabel('x (m)')
        axes[0].set_ylabel('y (m)')
        axes[0].axis('equal')
        axes[0].legend(fontsize=8)
        axes[1].plot(t, a['err'], 'k', label='|e_p|')
        axes[1].plot(t, a['p'][:, 2] - a['p_d'][:, 2], 'C1', lw=0.8, label='z - z_d')
        axes[1].set_ylabel('m')
        axes[1].set_xlabel('t (s)')
        axes[1].legend(fontsize=8)
    for ax in axes[1:]:
        ax.axvspan(o.window_s[0], o.window_s[1], color='0.9', zorder=0)
    fig.suptitle(f'{o.spec.label}: max {fmt(o.max)} rms {fmt(o.rms)} (window {o.window_s[0]:.2f}-'
                 f'{o.window_s[1]:.2f} s){lost}', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def bench_specs(duration_scale: float = 1.0, seeds=(1,)) -> list[BenchRun]:
    """Every run of `flap bench control` (durations from config/tasks.yaml, times duration_scale), once
    per seed (several seeds: labels end in _s<seed>)."""
    many = len(seeds) > 1
    out = []
    for seed in seeds:
        for s in _specs_one_seed(duration_scale):
            s.seed, s.seed_in_label = int(seed), many
            out.append(s)
    return out


def _specs_one_seed(duration_scale: float) -> list[BenchRun]:
    from flap_control.tasks import ATTITUDE_TASKS, POSITION_TASKS, load_tasks
    tasks = load_tasks()
    specs = []
    for task in ATTITUDE_TASKS:
        for ctl in ATTITUDE_CONTROLLERS:
            specs.append(BenchRun(task, 'attitude', ctl, duration_s=tasks[task]['duration_s'] * duration_scale))
    for task in POSITION_TASKS:
        for ctl in TRAJECTORY_CONTROLLERS:
            specs.append(BenchRun(task, 'position', 'tau3', ctl, duration_s=tasks[task]['duration_s'] * duration_scale))
    # task (a) with tau3 without the rate filter (with it: the table's a/tau3 run, same seed)
    specs.append(BenchRun('a', 'attitude', 'tau3', use_rate_filter=False, group='filter',
                         duration_s=tasks['a']['duration_s'] * duration_scale))
    return specs


def _table_rows(outcomes, kind):
    rows = []
    for o in outcomes:
        if o.spec.group != 'table' or o.spec.kind != kind:
            continue
        ctl = o.spec.trajectory_controller if kind == 'position' else o.spec.attitude_controller
        if o.spec.seed_in_label:
            ctl = f'{ctl}/s{o.spec.seed}'
        rows.append((o.spec.task, ctl, o))
    return rows


def _write_table(path: Path, rows) -> None:
    with path.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['task', 'controller', 'max', 'rms', 'finished'])
        for task, ctl, o in rows:
            w.writerow([task, ctl, '' if o.max is None else f'{o.max:.6g}', '' if o.rms is None else f'{o.rms:.6g}',
                        'true' if o.finished else 'false'])


def _print_table(title: str, unit: str, rows) -> None:
    print(f'\n{title} ({unit}, over the steady-state window)')
    print(f'{"task":<11}{"controller":<11}{"max":>10}{"rms":>10}  {"finished":<9}{"window (s)":<14}note')
    for task, ctl, o in rows:
        if o.error:
            note = f'ERROR (run failed, not scored): {o.error[:120]}'
        else:
            note = '' if o.finished else f'LOST: {o.end_reason} {o.end_detail.splitlines()[0] if o.end_detail else ""}'
        print(f'{task:<11}{ctl:<11}{fmt(o.max):>10}{fmt(o.rms):>10}  {str(o.finished).lower():<9}'
              f'{o.window_s[0]:5.2f}-{o.window_s[1]:<7.2f} {note}'.rstrip())


def control_main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap bench control', description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', default='runs/bench_control', help='output folder')
    ap.add_argument('--jobs', type=int, default=os.cpu_count() or 1, help='worker processes (default: all cores)')
    ap.add_argument('--no-plots', action='store_true')
    ap.add_argument('--duration-scale', type=float, default=1.0, help='scale every task duration (quick checks)')
    ap.add_argument('--only', default='', help='comma-separated run labels (e.g. a_tau3,v_circle_u_t1; with '
                    'several seeds without the _s<seed> suffix: every seed of that run)')
    ap.add_argument('--seeds', default='1', help='comma-separated simulator seeds (default 1); each run once per seed')
    args = ap.parse_args(argv)
    try:
        seeds = tuple(int(x) for x in args.seeds.split(',') if x.strip())
    except ValueError:
        seeds = ()
    if not seeds:
        print(f'flap bench control: --seeds {args.seeds!r}: not a comma-separated list of integers. Fix: e.g. --seeds 1,2,3',
              file=sys.stderr)
        return 2
    t_start = time.perf_counter()
    out_dir = Path(args.out)
    (out_dir / 'plots').mkdir(parents=True, exist_ok=True)
    specs = bench_specs(args.duration_scale, seeds)
    if args.only:
        keep = set(args.only.split(','))
        specs = [s for s in specs if s.label in keep or s.label.rsplit('_s', 1)[0] in keep]
    from tqdm import tqdm
    outcomes: list[RunOutcome] = []
    sim_total = sum(s.duration_s for s in specs)
    print(f'flap bench control: {len(specs)} runs ({sim_total:.0f} s simulated) on {args.jobs} processes', flush=True)
    import multiprocessing as mp
    with ProcessPoolExecutor(max_workers=max(1, args.jobs), mp_context=mp.get_context('fork')) as pool:
        futs = {pool.submit(run_one, s): s for s in specs}
        with tqdm(total=len(specs), unit='run', desc='bench control', file=sys.stderr) as bar:
            for f in as_completed(futs):
                o = f.result()
                outcomes.append(o)
                bar.set_postfix_str(f'{o.spec.label} x{o.sim_time_s / max(o.wall_s, 1e-9):.1f}')
                bar.update(1)
        order = {s.label: i for i, s in enumerate(specs)}
        outcomes.sort(key=lambda o: order[o.spec.label])
        if not args.no_plots:
            list(pool.map(_plot_star, [(o, out_dir / 'plots' / f'{o.spec.label}.png') for o in outcomes]))
    att, trj = _table_rows(outcomes, 'attitude'), _table_rows(outcomes, 'position')
    _write_table(out_dir / 'attitude_table.csv', att)
    _write_table(out_dir / 'trajectory_table.csv', trj)
    with (out_dir / 'runs.csv').open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['label', 'task', 'attitude_controller', 'trajectory_controller', 'rate_filter', 'max', 'rms',
                    'finished', 'end_reason', 'end_detail', 'window_start_s', 'window_end_s', 'sim_time_s', 'wall_s',
                    'rtf', 'upsilon_torque', 'upsilon_bias', 'step_rms', 'error'])
        for o in outcomes:
            s = o.spec
            w.writerow([s.label, s.task, s.attitude_controller, s.trajectory_controller, s.use_rate_filter, o.max, o.rms,
                        o.finished, o.end_reason, (o.end_detail or '').splitlines()[0] if o.end_detail else '',
                        o.window_s[0], o.window_s[1], o.sim_time_s, round(o.wall_s, 3),
                        round(o.sim_time_s / o.wall_s, 3) if o.wall_s else '', o.upsilon_torque, o.upsilon_bias,
                        ' '.join(f'{v:.6g}' for v in o.step_rms), o.error])
    rule = next((o.window_rule for o in outcomes if o.window_rule), '')
    _print_table('Attitude tasks: Psi', 'dimensionless', att)
    _print_table('Position tasks (tau3 inside): |e_p|', 'm', trj)
    print(f'\nsteady-state window: {rule}')
    steps = [o for o in outcomes if o.step_rms]
    if steps:
        print('\nEuler-step tasks: Psi RMS over each step period (its own 2 s, from the step on)')
        for o in steps:
            print(f'  {o.spec.label:<16}' + ' '.join(f'{v:7.3f}' for v in o.step_rms))
    on = next((o for o in outcomes if o.spec.group == 'table' and o.spec.label == 'a_tau3'), None)
    off = next((o for o in outcomes if o.spec.group == 'filter'), None)
    if on is not None and off is not None:
        print('\nTask (a), tau3, rate filter on (the table run) vs off (raw /flap/imu rates):')
        print(f'  Psi RMS: filter on {fmt(on.rms)}, off {fmt(off.rms)} (change off - on: '
              f'{fmt(None if on.rms is None or off.rms is None else off.rms - on.rms)})')
        print(f'  command oscillation upsilon (torque |.| over axes): on {fmt(on.upsilon_torque)}, '
              f'off {fmt(off.upsilon_torque)}; bias/rudder commands: on {fmt(on.upsilon_bias)}, off {fmt(off.upsilon_bias)}')
        with (out_dir / 'filter_comparison.csv').open('w', newline='') as fh:
            w = csv.writer(fh)
            w.writerow(['rate_filter', 'psi_max', 'psi_rms', 'upsilon_torque', 'upsilon_commands', 'finished'])
            for o in (on, off):
                w.writerow([o.spec.use_rate_filter, o.max, o.rms, o.upsilon_torque, o.upsilon_bias, o.finished])
    errors = [o for o in outcomes if o.error]
    for o in errors:
        print(f'run {o.spec.label} failed: {o.error}', file=sys.stderr)
    cpu = sum(o.wall_s for o in outcomes)
    print(f'\n{len(outcomes)} runs, {sum(o.sim_time_s for o in outcomes):.1f} s simulated, {cpu:.1f} s of worker time '
          f'(embedded closed loop x{sum(o.sim_time_s for o in outcomes) / max(cpu, 1e-9):.2f} real time per process); '
          f'tables, runs.csv and plots in {out_dir}')
    print(f'wall_s={time.perf_counter() - t_start:.3f}')
    return 1 if errors else 0


def _plot_star(args):
    try:
        plot_run(*args)
    except Exception as exc:  # noqa: BLE001 - a plot failure must not lose the tables
        print(f'plot {args[1]} failed: {exc}', file=sys.stderr)
