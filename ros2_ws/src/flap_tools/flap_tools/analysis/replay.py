"""`flap replay RUN --controller NAME [--mode stack|attitude] [--task T] [--out DIR]`.

Feeds a log's recorded pose and IMU through the controller algorithms open-loop (the same
flap_control.stack.ControlStack the embedded runner uses) and writes what they command beside what
was recorded: a new bag folder (default RUN's folder /replay_<NAME>) holding every recorded message
unchanged plus the replayed outputs under the prefix /replay/<NAME> (e.g.
/replay/tau1/flap/actuators/command), a comparison plot (recorded vs replayed per actuator joint,
and their difference) and error figures (max |diff|, RMS diff, exact matches) in replay.json.

Modes:
- stack (default for simulator bags): the whole stack (filter, ESO, reference, trajectory, attitude,
  allocation) with the task and controllers given; imu -> on_imu, pose -> on_pose in file order and
  a control tick (on_tick) in the runner's order. Replaying an embedded-runner log with the runner's
  own settings reproduces its commands exactly.
- attitude (default for imported real flights): the recorded attitude setpoints (R_d; Omega_d = 0 when
  the log has none) drive the attitude controller with the recorded pose and (filtered) rates, so
  controllers are compared on the same inputs; the flapping frequency is not re-computed. Rows the
  authors' logger wrote twice with the same stamp are fed once.
"""
from __future__ import annotations

import argparse
import inspect
import json
import sys
from pathlib import Path

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import stamp_to_ns

PREFIX = '/replay'


def replay_topic(name: str, topic: str) -> str:
    """Topic of a replayed output: /replay/<controller>/<topic>."""
    return f'{PREFIX}/{name}{topic}'


def run_replay(path, controller: str, out_dir=None, mode: str | None = None, task: str | None = None,
               trajectory_controller: str | None = None, robot=None, label: str | None = None,
               tick_on: str | None = None) -> dict:
    """Replay one bag; returns the comparison dict (also saved as replay.json in out_dir)."""
    from flap_control.stack import ControlStack
    from flap_msgs_py.bag import BagWriter, open_bag

    from flap_tools.analysis.runlog import IMPORT_REPORT

    reader = open_bag(path)
    src = Path(reader.path)
    report_path = src.parent / IMPORT_REPORT
    imported = report_path.is_file()
    mode = mode or ('attitude' if imported else 'stack')
    if mode not in ('stack', 'attitude'):
        raise ValueError(f'--mode {mode!r}: choose stack or attitude')
    label = label or controller
    kw = {}
    if 'tick_on' in inspect.signature(ControlStack.from_config).parameters:
        # attitude mode: no tick of the stack's own reference; stack mode: as asked (runner's setting)
        kw['tick_on'] = 'timer' if mode == 'attitude' else (tick_on or 'pose')
    elif tick_on is not None:
        raise ValueError('--tick-on: this ControlStack has no tick_on setting')
    stack = ControlStack.from_config(task=task or 'hover', attitude_controller=controller,
                                     trajectory_controller=trajectory_controller, robot=robot, **kw)
    out_dir = Path(out_dir) if out_dir is not None else src.parent / f'replay_{label}'
    types = reader.topics()
    replayed: list = []      # (t_ns, topic, msg)
    skipped_dupes = 0
    last_stamp: dict = {}
    t_cur = None

    def emit(items, t_ns):
        for topic, msg in items:
            replayed.append((t_ns, topic, msg))

    with BagWriter(out_dir, name=out_dir.name, overwrite=True) as bag:
        for topic, type_name, t_ns, data in reader.raw_messages():
            bag.write_serialized(topic, type_name, data, t_ns)
            if topic not in (C.IMU.name, C.POSE.name) and not (mode == 'attitude' and topic == C.SETPOINT_ATTITUDE.name):
                continue
            msg = reader.decode(topic, type_name, t_ns, data)
            if mode == 'attitude':
                st = stamp_to_ns(msg.header.stamp)
                if last_stamp.get(topic) == st:
                    skipped_dupes += 1
                    continue
                last_stamp[topic] = st
                if topic == C.IMU.name:
                    emit(stack.on_imu(t_ns, msg), t_ns)
                elif topic == C.POSE.name:
                    emit(stack.on_pose(t_ns, msg), t_ns)
                else:
                    if not msg.points[0].velocities:       # not logged: attitude hold, Omega_d = 0
                        from geometry_msgs.msg import Twist
                        msg.points[0].velocities = [Twist()]
                        msg.points[0].accelerations = [Twist()]
                    emit(stack.deliver(C.SETPOINT_ATTITUDE.name, msg), t_ns)
            else:
                # the runner's order per physics step: on_imu, on_pose, then on_tick (gated by the stack's
                # own period; a no-op when the stack ticks on pose). The runner logs the initial state
                # (t = 0, before its first step) without giving it to the controller.
                if t_ns == 0:
                    continue
                if t_cur is not None and t_ns != t_cur:
                    emit(stack.on_tick(t_cur), t_cur)
                t_cur = t_ns
                if topic == C.IMU.name:
                    emit(stack.on_imu(t_ns, msg), t_ns)
                elif topic == C.POSE.name:
                    emit(stack.on_pose(t_ns, msg), t_ns)
        if mode == 'stack' and t_cur is not None:
            emit(stack.on_tick(t_cur), t_cur)
        for t_ns, topic, msg in replayed:
            bag.write(replay_topic(label, topic), msg, t_ns, qos=C.TORQUE_COMMAND.qos)
    result = compare(src, replayed, label, mode)
    result.update({'source': str(src), 'bag': str(out_dir), 'mode': mode, 'controller': controller,
                   'task': task or 'hover', 'duplicate_rows_skipped': skipped_dupes,
                   'stack': stack.describe()})
    fig = plot_comparison(result, label)
    if fig is not None:
        from flap_tools.analysis.plots import save
        result['plot'] = str(save(fig, out_dir / 'replay_commands.png'))
    (out_dir / 'replay.json').write_text(json.dumps(_without_series(result), indent=2) + '\n')
    return result


def _without_series(result: dict) -> dict:
    """The comparison without the per-sample arrays (for replay.json)."""
    out = dict(result)
    out['joints'] = {j: {k: v for k, v in d.items() if k not in ('t_s', 'recorded', 'replayed')}
                     for j, d in result['joints'].items()}
    return out


def _command_series(items) -> dict:
    """{joint: (t_ns array, values array)} from (t_ns, JointState) items, merged by name."""
    out: dict = {}
    for t_ns, msg in items:
        for n, v in zip(msg.name, msg.position):
            out.setdefault(n, ([], []))
            out[n][0].append(int(t_ns))
            out[n][1].append(float(v))
    return {k: (np.asarray(t, dtype=np.int64), np.asarray(v)) for k, (t, v) in out.items()}


def compare(src, replayed, label: str, mode: str) -> dict:
    """Recorded vs replayed actuator commands: per joint max |diff|, RMS diff, exact matches, with the
    replayed command at each recorded command's time (the last replayed one at or before it)."""
    from flap_msgs_py.bag import open_bag
    rec = _command_series([(t, m) for _, t, m in open_bag(src).messages([C.ACTUATOR_COMMAND.name])])
    rep = _command_series([(t, m) for t, topic, m in replayed if topic == C.ACTUATOR_COMMAND.name])
    t0 = min((int(t[0]) for t, _ in rec.values() if t.size), default=0)
    joints = {}
    for j in sorted(set(rec) & set(rep)):
        tr, vr = rec[j]
        tp, vp = rep[j]
        idx = np.searchsorted(tp, tr, side='right') - 1
        ok = idx >= 0
        d = vp[np.clip(idx, 0, None)][ok] - vr[ok]
        exact = bool(ok.all() and tr.size == tp.size and np.array_equal(tr, tp) and np.array_equal(vr, vp))
        joints[j] = {'samples_recorded': int(tr.size), 'samples_replayed': int(tp.size),
                     'compared': int(ok.sum()),
                     'max_abs_diff': float(np.max(np.abs(d))) if d.size else None,
                     'rms_diff': float(np.sqrt(np.mean(d * d))) if d.size else None,
                     'identical': exact,
                     'correlation': (float(np.corrcoef(vr[ok], vp[np.clip(idx, 0, None)][ok])[0, 1])
                                     if ok.sum() > 2 and np.std(vr[ok]) > 0 and np.std(vp[idx[ok]]) > 0 else None),
                     't_s': ((tr[ok] - t0) / 1e9).tolist(), 'recorded': vr[ok].tolist(),
                     'replayed': vp[np.clip(idx, 0, None)][ok].tolist()}
    return {'label': label, 'joints': joints,
            'only_recorded': sorted(set(rec) - set(rep)), 'only_replayed': sorted(set(rep) - set(rec)),
            'identical': bool(joints) and all(v['identical'] for v in joints.values())
            and not (set(rec) ^ set(rep))}


def plot_comparison(result: dict, label: str):
    """Recorded vs replayed command per joint (left) and their difference (right)."""
    joints = result['joints']
    if not joints:
        return None
    from flap_msgs_py.contract import ACTUATOR_UNITS
    from flap_tools.analysis.plots import _figure
    names = list(joints)
    fig, axes = _figure(len(names), 2, size=(12.0, 2.2 * len(names) + 0.8), sharex=True)
    for row, j in zip(axes, names):
        d = joints[j]
        t = np.asarray(d['t_s'])
        row[0].plot(t, d['recorded'], lw=1.0, label='recorded')
        row[0].plot(t, d['replayed'], lw=1.0, ls='--', label=f'replayed ({label})')
        row[0].set_ylabel(f'{j} ({ACTUATOR_UNITS.get(j, "-")})')
        row[0].legend(fontsize=8, loc='upper right')
        row[1].plot(t, np.asarray(d['replayed']) - np.asarray(d['recorded']), lw=0.8, color='tab:red',
                    label='replayed - recorded')
        row[1].set_ylabel(f'diff ({ACTUATOR_UNITS.get(j, "-")})')
        row[1].set_title(f"max |diff| {d['max_abs_diff']:.3g}, RMS {d['rms_diff']:.3g}", fontsize=9)
        for ax in row:
            ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel('time (s)')
    fig.suptitle(f"replay through {label} ({result.get('mode', '')} mode) vs the recorded commands")
    return fig


def scenario_settings(name_or_path) -> dict:
    """{'task', 'attitude_controller', 'trajectory_controller', 'robot'} of a scenario file, as the
    embedded runner builds its ControlStack from it (None where the scenario leaves one empty)."""
    from flap_sim.robot import load_robot
    from flap_sim.scenario import load_scenario
    raw = load_scenario(name_or_path).raw
    return {'task': raw['task'] or None, 'attitude_controller': raw['attitude_controller'] or None,
            'trajectory_controller': raw['trajectory_controller'] or None,
            'robot': str(load_robot(raw['robot']).source)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap replay', description='feed a log through the controllers open-loop')
    ap.add_argument('run', help='bag folder or .mcap')
    ap.add_argument('--controller', default=None,
                    help="attitude controller: tau1 | tau2 | tau3 (default: the --scenario's)")
    ap.add_argument('--scenario', default=None,
                    help='stack mode: take task, controllers and robot from this scenario (the one `flap run` ran)')
    ap.add_argument('--mode', choices=('stack', 'attitude'), default=None,
                    help='stack: whole control stack (default for simulator bags); attitude: recorded R_d '
                         'through the attitude controller (default for imported flights)')
    ap.add_argument('--task', default=None, help='task of config/tasks.yaml for stack mode (default hover)')
    ap.add_argument('--trajectory-controller', default=None, help='u_t1 | u_t2 | u_t3 (stack mode)')
    ap.add_argument('--tick-on', choices=('pose', 'timer'), default=None,
                    help="stack mode: when the stack's control tick runs (as the run that made the log)")
    ap.add_argument('--robot', default=None, help='robot name or config path (default config/robot.yaml)')
    ap.add_argument('--out', default=None, help='output bag folder (default RUN folder/replay_<controller>)')
    args = ap.parse_args(argv)
    from flap_msgs_py.bag import BagError
    from flap_msgs_py.config import ConfigError
    try:
        ctl, task, traj, robot = args.controller, args.task, args.trajectory_controller, args.robot
        if args.scenario is not None:
            sc = scenario_settings(args.scenario)
            ctl, task = ctl or sc['attitude_controller'], task or sc['task']
            traj, robot = traj or sc['trajectory_controller'], robot or sc['robot']
        if not ctl:
            raise ValueError('give --controller tau1|tau2|tau3 (or a --scenario that names one)')
        res = run_replay(args.run, ctl, args.out, mode=args.mode, task=task,
                         trajectory_controller=traj, robot=robot, tick_on=args.tick_on)
    except (BagError, ConfigError, FileNotFoundError, ValueError, KeyError) as exc:
        print(f'flap replay: {exc}', file=sys.stderr)
        return 2
    print(f"replayed {res['source']} through {res['controller']} ({res['mode']} mode) -> {res['bag']}")
    for j, d in res['joints'].items():
        print(f"  {j:<16} compared {d['compared']:>6}  max |diff| {d['max_abs_diff']:.4g}  RMS {d['rms_diff']:.4g}"
              f"  corr {d['correlation'] if d['correlation'] is None else round(d['correlation'], 3)}"
              f"  identical {d['identical']}")
    print(f"  identical overall: {res['identical']}; plot {res.get('plot')}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
