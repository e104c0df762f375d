"""`flap bench ros`: the closed-loop ROS graph's speed and its realtime flight, per layout.

    flap bench ros [--layouts per_node,composed] [--duration-scale 1.0] [--out runs/bench_ros]

For each layout of config/graphs/closed_loop.yaml (per_node: every control node a process; composed:
the control nodes in one process), with sim_node, the recorder and the simulator's full topic set on:

- lockstep: a hover of --lockstep-duration simulated s; sim time over wall time between the first
  and the last /clock message (flap_tools.rosgraph.clock_timing);
- realtime: a hover (20 s) and the ventral circle v_circle (30 s), tau3 + u_t1, scored like the
  embedded runner (flap_tools.runner) flying the same scenario and seed: |e_p| RMS of the ground
  truth against the position setpoint over the embedded run's steady-state window
  (flap_tools.analysis.metrics.analyze_bag), and timed from the bag's publish times (each
  publisher's wall clock): the gaps between consecutive attitude commands (the /flap/actuators/command
  messages holding wing_bias_left), the tick latency (that command's publication minus the
  publication of the /flap/imu sample stamped with its tick), and the simulator's lag behind the
  wall clock (each /flap/imu sample's publication minus its stamp, less the smallest such offset
  of the run, i.e. relative to the run's most punctual step).

Each run also reports the CPU time of all its processes (start-up included): on a shared machine
the wall-clock figures depend on the others' load, the CPU time much less.

Prints a table, then key=value lines (per_node unprefixed, composed with `composed_`), the last one
`rtf_ros_lockstep=<float>` (of the first layout). --duration-scale shortens every run (quick checks).
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
from pathlib import Path

import numpy as np

from flap_msgs_py import contract as C

LAYOUTS = ('per_node', 'composed')
REALTIME_RUNS = (('hover', 20.0, 1), ('v_circle', 30.0, 2))     # task, simulated s, seed


def _scenario(task: str, duration_s: float, seed: int, name: str) -> dict:
    from .control import BenchRun
    sc = BenchRun(task, 'position', 'tau3', 'u_t1', duration_s=duration_s, seed=seed).scenario()
    sc['name'] = name
    sc['ground'] = {'enabled': False, 'end_on_contact': False}    # score the whole span
    sc['publish'] = {}                                              # the simulator's own rates
    return sc


def _p99(values) -> float:
    return float(np.percentile(values, 99)) if len(values) else math.nan


def bag_timing(bag) -> dict:
    """{cmd_gap_p99_ms, tick_latency_p99_ms, sim_lag_p99_ms, cmd_rate_hz} from a bag's publish times."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    folder = Path(bag)
    path = sorted(folder.glob('*.mcap'))[0] if folder.is_dir() else folder
    imu_pub: dict = {}
    cmd = []                                      # (stamp_ns, publish_ns) of attitude commands
    with path.open('rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _s, _c, m, msg in reader.iter_decoded_messages(topics=[C.IMU.name, C.ACTUATOR_COMMAND.name]):
            st = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if _c.topic == C.IMU.name:
                imu_pub.setdefault(st, m.publish_time)
            elif 'wing_bias_left' in msg.name:
                cmd.append((st, m.publish_time))
    out = {'cmd_gap_p99_ms': math.nan, 'tick_latency_p99_ms': math.nan, 'sim_lag_p99_ms': math.nan,
           'cmd_rate_hz': math.nan}
    if imu_pub:
        st = np.array(sorted(imu_pub), dtype=np.int64)
        off = np.array([imu_pub[s] for s in st], dtype=np.int64) - st
        out['sim_lag_p99_ms'] = _p99((off - off.min()) * 1e-6)
    if len(cmd) > 2:
        pub = np.sort(np.array([p for _s, p in cmd], dtype=np.int64))
        out['cmd_gap_p99_ms'] = _p99(np.diff(pub) * 1e-6)
        out['cmd_rate_hz'] = (len(pub) - 1) / ((pub[-1] - pub[0]) * 1e-9)
        lat = [(p - imu_pub[s]) * 1e-6 for s, p in cmd if s in imu_pub]
        out['tick_latency_p99_ms'] = _p99(lat)
    return out


def embedded_run(sc: dict, out_dir: Path) -> dict:
    """The embedded runner on the scenario: {pos_rms_m, window}."""
    from flap_control.stack import ControlStack
    from flap_sim.simulator import Simulator
    from flap_tools.analysis.metrics import analyze_bag
    from flap_tools.runner import run_scenario
    sim = Simulator(scenario=sc)
    stack = ControlStack.from_config(task=sc['task'], attitude_controller='tau3', trajectory_controller='u_t1',
                                     robot=sim.robot.source)
    res = run_scenario(sim.scenario, simulator=sim, controller=stack, out_dir=out_dir, log=lambda s: None)
    m = analyze_bag(res.bag_path)
    return {'pos_rms_m': m.get('pos_err_rms'), 'window': m.get('window_s'), 'finished': bool(res.success)}


def ros_realtime(sc: dict, out: Path, layout: str, window, timeout_s: float) -> dict:
    from flap_tools.analysis.metrics import analyze_bag
    from flap_tools.rosgraph import run_graph
    res = run_graph(sc, out, task=sc['task'], pacing='realtime', timeout_s=timeout_s, layout=layout)
    row = {'exit_code': res['exit_code'], 'pos_rms_m': math.nan, 'cpu_s': res['cpu_s'], 'sim_s': res['sim_time_s']}
    try:
        row['pos_rms_m'] = analyze_bag(out, window=window).get('pos_err_rms')
        row.update(bag_timing(out))
    except (FileNotFoundError, OSError, ValueError, IndexError) as exc:
        row['error'] = str(exc)
    if res['exit_code'] != 0:
        print(res['output'][-2000:], file=sys.stderr)
    return row


def ros_lockstep(duration_s: float, out: Path, layout: str, timeout_s: float) -> dict:
    from flap_tools.rosgraph import run_graph
    sc = _scenario('hover', duration_s, 1, f'bench_ros_lockstep_{layout}')
    res = run_graph(sc, out, task='hover', pacing='lockstep', timeout_s=timeout_s, layout=layout)
    held = sum('holding the last commands' in ln for ln in res['output'].splitlines())
    return {'rtf': res['rtf'], 'held': held, 'exit_code': res['exit_code'], 'sim_s': res['sim_time_s'],
            'wall_s': res['wall_s'], 'cpu_s': res['cpu_s']}


def _f(v, nd=4) -> str:
    return 'nan' if v is None or not math.isfinite(v) else f'{v:.{nd}f}'


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap bench ros', description=__doc__.split('\n\n')[0])
    ap.add_argument('--layouts', default=','.join(LAYOUTS), help='comma-separated: per_node, composed')
    ap.add_argument('--duration-scale', type=float, default=1.0, help='scale every run (quick checks)')
    ap.add_argument('--lockstep-duration', type=float, default=3.0, help='simulated s of the lockstep hover')
    ap.add_argument('--out', default='runs/bench_ros', help='folder of the bags')
    ap.add_argument('--timeout', type=float, default=300.0, help='s of wall time before a run is stopped')
    args = ap.parse_args(argv)
    layouts = [x for x in args.layouts.split(',') if x]
    bad = [x for x in layouts if x not in LAYOUTS]
    if bad:
        ap.error(f'unknown layout {bad[0]!r}: use {", ".join(LAYOUTS)}')
    out = Path(args.out)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    load = os.getloadavg()
    print(f'flap bench ros: layouts {layouts}, {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} '
          f'{load[2]:.2f} at the start', flush=True)
    runs = [(task, dur * args.duration_scale, seed) for task, dur, seed in REALTIME_RUNS]
    emb = {}
    for task, dur, seed in runs:
        emb[task] = embedded_run(_scenario(task, dur, seed, f'bench_ros_{task}'), out / f'embedded_{task}')
        print(f'embedded {task}: |e_p| RMS {_f(emb[task]["pos_rms_m"])} m over {emb[task]["window"]}', flush=True)
    results = {}
    for layout in layouts:
        r = {'lockstep': ros_lockstep(args.lockstep_duration * args.duration_scale, out / f'{layout}_lockstep',
                                      layout, args.timeout)}
        print(f'{layout} lockstep: x{r["lockstep"]["rtf"]:.3f} real time, {r["lockstep"]["held"]} tick(s) held',
              flush=True)
        for task, dur, seed in runs:
            r[task] = ros_realtime(_scenario(task, dur, seed, f'bench_ros_{task}'), out / f'{layout}_{task}',
                                   layout, emb[task]['window'], args.timeout)
            print(f'{layout} realtime {task}: {r[task]}', flush=True)
        results[layout] = r
    print(f'\n{"layout":<10}{"run":<10}{"|e_p| RMS m":>12}{"embedded":>10}{"cmd Hz":>8}{"gap p99":>9}'
          f'{"lat p99":>9}{"lag p99":>9}{"CPU s":>8}  (ms; CPU s of all processes, start-up included)')
    for layout, r in results.items():
        for task, _d, _s in runs:
            x = r[task]
            print(f'{layout:<10}{task:<10}{_f(x["pos_rms_m"]):>12}{_f(emb[task]["pos_rms_m"]):>10}'
                  f'{_f(x.get("cmd_rate_hz"), 1):>8}{_f(x.get("cmd_gap_p99_ms"), 1):>9}'
                  f'{_f(x.get("tick_latency_p99_ms"), 2):>9}{_f(x.get("sim_lag_p99_ms"), 2):>9}'
                  f'{_f(x.get("cpu_s"), 1):>8}')
        print(f'{layout:<10}{"lockstep":<10} x{r["lockstep"]["rtf"]:.3f} real time ({r["lockstep"]["sim_s"]:.2f} s '
              f'simulated in {r["lockstep"]["wall_s"]:.2f} s, {r["lockstep"]["held"]} tick(s) held, '
              f'{r["lockstep"]["cpu_s"]:.1f} CPU s)')
    load = os.getloadavg()
    print(f'load average at the end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}')
    lines = []
    for layout, r in reversed(list(results.items())):
        pre = '' if layout == 'per_node' else f'{layout}_'
        short = {'hover': 'hover', 'v_circle': 'circle'}
        for task, _d, _s in runs:
            lines.append(f'{pre}rt_{short[task]}_pos_rms_m={_f(r[task]["pos_rms_m"], 5)}')
            lines.append(f'{pre}emb_{short[task]}_pos_rms_m={_f(emb[task]["pos_rms_m"], 5)}')
        worst = {k: max((r[t].get(k, math.nan) for t, _d, _s in runs), key=lambda v: -math.inf if math.isnan(v) else v)
                 for k in ('cmd_gap_p99_ms', 'tick_latency_p99_ms', 'sim_lag_p99_ms')}
        lines.append(f'{pre}rt_cmd_gap_p99_ms={_f(worst["cmd_gap_p99_ms"], 2)}')
        lines.append(f'{pre}rt_tick_latency_p99_ms={_f(worst["tick_latency_p99_ms"], 2)}')
        lines.append(f'{pre}rt_sim_lag_p99_ms={_f(worst["sim_lag_p99_ms"], 2)}')
        lines.append(f'{pre}rtf_ros_lockstep={r["lockstep"]["rtf"]:.4f}')
    print('\n'.join(lines))
    failed = [f'{lay} {k}' for lay, r in results.items() for k, x in r.items() if x.get('exit_code')]
    if failed:
        print(f'runs that did not exit 0: {failed}', file=sys.stderr)
    return 1 if failed else 0
