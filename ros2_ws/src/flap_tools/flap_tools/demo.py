"""`make demo` / `flap demo`: the closed loop flies the ventral circle over real DDS.

config/graphs/closed_loop.yaml through `flap launch`: sim_node (lockstep: the simulator waits for
each control tick's commands, so the run is deterministic), the filter, ESO, reference, trajectory and
attitude units composed in one process (--layout per_node: each its own process), and the recorder.
Default: task v_circle (docs/model.md 5: p_d = (2 - 2 cos 0.2 pi t, 2 sin 0.2 pi t, 0) from the start
point, d_T = [1 0 0]) with the paper's
proposed u_t1 + tau3 for 30 s simulated, with control.yaml's default gain set ('xwing_sim', README
flap_control); other controllers are a flag away. The exit code is 0 when the
run and its analysis completed, whether or not the robot stayed up; a lost robot is printed as the
run's result (end reason and time), not hidden. Afterwards the bag is analysed with `analyze_run`
(flap_tools.analysis: metrics over the steady-state window + plots + report) and the tracking
metrics and the paths of the log and plots are printed.

    flap demo [--task v_circle] [--duration 30] [--attitude-controller tau3] [--trajectory-controller u_t1]
              [--pacing lockstep] [--layout composed] [--out runs/demo_<UTC time>]
"""
from __future__ import annotations

import argparse
import sys
from datetime import datetime, timezone
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap demo', description=__doc__.split('\n\n')[0])
    ap.add_argument('--task', default='v_circle', help='config/tasks.yaml task')
    ap.add_argument('--duration', type=float, default=30.0, help='simulated seconds')
    ap.add_argument('--attitude-controller', default='tau3', help='tau1 | tau2 | tau3')
    ap.add_argument('--trajectory-controller', default='u_t1', help='u_t1 | u_t2 | u_t3')
    ap.add_argument('--pacing', default='lockstep', choices=('lockstep', 'realtime', 'free'))
    ap.add_argument('--layout', default='composed', choices=('composed', 'per_node'),
                    help='the control units in one process (composed) or one process each (per_node)')
    ap.add_argument('--out', default=None, help='bag folder (default runs/demo_<UTC time>)')
    ap.add_argument('--timeout', type=float, default=1800.0, help='s of wall time before the run is stopped')
    args = ap.parse_args(argv)

    from flap_tools.bench.control import BenchRun
    from flap_tools.rosgraph import run_graph
    from flap_control.tasks import load_tasks

    tasks = load_tasks()
    if args.task not in tasks:
        print(f'flap demo: unknown task {args.task!r}: choose one of {sorted(tasks)}', file=sys.stderr)
        return 2
    kind = tasks[args.task]['kind']
    out = Path(args.out or f'runs/demo_{datetime.now(timezone.utc).strftime("%Y_%m_%d-%H_%M_%S")}').resolve()
    spec = BenchRun(args.task, kind, args.attitude_controller,
                   args.trajectory_controller if kind == 'position' else '', duration_s=args.duration)
    scenario = spec.scenario()
    scenario['name'] = f'demo_{args.task}'
    scenario['description'] = (f'flap demo: task {args.task} ({tasks[args.task]["description"]}), '
                               f'{args.attitude_controller}' + (f' + {args.trajectory_controller}' if kind == 'position' else '')
                               + f' over DDS, pacing {args.pacing}')
    scenario['publish'] = {}                    # the simulator's full topic set, for the log and Foxglove
    print(f'flap demo: {args.task} ({tasks[args.task]["description"]}), {args.attitude_controller}'
          f'{" + " + args.trajectory_controller if kind == "position" else ""}, {args.duration:g} s simulated, '
          f'pacing {args.pacing}, layout {args.layout}: sim + filter + ESO + reference + trajectory + attitude '
          f'+ recorder over DDS ...',
          flush=True)
    res = run_graph(scenario, out, task=args.task, attitude_controller=args.attitude_controller,
                    trajectory_controller=args.trajectory_controller, pacing=args.pacing, timeout_s=args.timeout,
                    quiet=False, layout=args.layout)
    if not (out / 'metadata.yaml').exists():
        print(f'flap demo: no bag was written (flap launch exit code {res["exit_code"]})', file=sys.stderr)
        return res['exit_code'] or 1
    print(f'\nflap demo: flap launch exit code {res["exit_code"]} (sim_node exits 1 when the robot is lost: '
          f'ground contact or runaway); {res["sim_time_s"]:.2f} s simulated in {res["wall_s"]:.1f} s wall '
          f'(x{res["rtf"]:.2f}, DDS domain {res["domain_id"]})')
    from flap_tools.analysis.report import analyze_run, text_summary
    analysis = analyze_run(str(out), None, plots=True)
    m = analysis['metrics']
    print(text_summary(m))
    print('\ntracking metrics (analysis: flap_tools.analysis.metrics over the steady-state window '
          f'{m.get("window_s")}):')
    for key, unit in (('pos_err_max', 'm'), ('pos_err_rms', 'm'), ('psi_max', ''), ('psi_rms', '')):
        v = m.get(key)
        print(f'  {key:<12} {"n/a" if v is None else f"{v:.4f}"} {unit}')
    print(f'\nlog:   {out}  (open {out.name}.mcap in Foxglove, or `flap analyze {out}`)')
    print(f'plots: {analysis["out_dir"]}' + (f'  (report {analysis["report"]["html"]})' if analysis.get('report') else ''))
    if res['exit_code'] == 0:
        print(f'\nresult: flew the full {args.duration:g} s')
    else:
        print(f'\nresult: the robot was LOST after {res["sim_time_s"]:.2f} s of {args.duration:g} s '
              f'(sim_node ended the run: ground contact or runaway; see its log above)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
