"""`flap identify flight FLIGHT... --out DIR`: fit what real flight logs identify (identify.fit), write a
robot the project takes as is and report the fit.

Outputs in DIR:
- robot.yaml: the base robot (`--robot`), renamed; bridge.yaml: config/bridge.yaml with the fitted
  PWM maps (motor: us_per_unit nominal, neutral_us from the hover offset; servos: us_per_unit =
  nominal / k_j, neutral_us at the fitted trim: the real robot's zero-moment PWM is the simulator's
  zero command; the simulator's own moment at zero command, sim_omega_dot_zero_command in
  identify.json, is not removed: no robot-config key holds a trim moment). `flap predict DIR/robot.yaml FLIGHT` picks up
  bridge.yaml and the delays of identify.json beside it; the bridge flies with `--bridge`/its config path.
- identify.json (figures, uncertainties, data issues), report.md, prediction plots and JSON.
Fit flights: all but the last given (one flight: fit and evaluation on the same log); --eval names
others. The strip-velocity conventions of config/aero.yaml are each fitted and evaluated.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import sys
from pathlib import Path

import numpy as np
import yaml

CONVENTIONS = ('strip_point', 'wing_com_plus_offset')


def fitted_bridge(cmap_raw: dict, names, k, u0, u_sim0, motor: dict, band) -> dict:
    """config/bridge.yaml's `bridge` section with the fitted channel maps (module docstring)."""
    out = copy.deepcopy(cmap_raw)
    ch = out['channels']
    ch['band_from_robot'] = ''
    for j, name in enumerate(names):
        c = ch['joints'][name]
        s = -1.0 if c['inverted'] else 1.0
        kk = max(float(k[j]), motor['min_gain'])
        c['us_per_unit'] = float(round(float(c['us_per_unit']) / kk, 4))
        c['neutral_us'] = float(round(min(max(float(c['neutral_us']) + s * float(c['us_per_unit']) * kk * float(u0[j]),
                                               c['min_us']), c['max_us']), 3))
    m = ch['joints'][motor['joint']]
    m['neutral_us'] = float(round(float(m.get('failsafe_us', m['neutral_us'])) + float(motor['us_per_hz'] * motor['f0_hz']), 3))
    m['us_per_unit'] = float(round(float(motor['us_per_hz']), 4))
    m['value_min'], m['value_max'] = float(band[0]), float(band[1])
    return out


def identify(fit_paths, eval_paths, robot, out_dir: Path, cfg: dict, eval_windows: int, conventions, log=print,
             closed_loop: bool = True) -> dict:
    from flap_bridge.channel_map import ChannelMap
    from flap_msgs_py.config import read_yaml, robot_file
    from flap_tools.flight_import import channel_map
    from . import fit as F
    from .flightdata import issues_line, load_flight
    from .predict import WindowSimulator, plot_prediction, predict_flight, summarize

    fc, pc = cfg['fit'], cfg['predict']
    out_dir.mkdir(parents=True, exist_ok=True)
    cmap = channel_map()
    fds = {}
    for p in list(fit_paths) + [p for p in eval_paths if p not in fit_paths]:
        fds[p] = load_flight(p, cfg, cmap=cmap)
        log(issues_line(fds[p]))
    rpath = robot_file(robot)
    base_raw = read_yaml(rpath)
    bridge_raw = read_yaml(_bridge_path())
    result = {'robot_base': str(rpath), 'fit_flights': [str(p) for p in fit_paths],
              'eval_flights': [str(p) for p in eval_paths], 'conventions': {}, 'data_issues':
              {Path(p).name: fd.issues for p, fd in fds.items()}}
    samples = F.fit_samples([fds[p] for p in fit_paths], fc['accel_smoothing_samples'], fc['fit_fraction'])
    n_fit = sum(len(s['t']) for s in samples)
    if n_fit < 50:
        from flap_msgs_py.errors import UserError
        raise UserError(f"fit flights {[Path(p).name for p in fit_paths]}: {n_fit} airborne mocap samples away from "
                        f"gaps and segment ends; at least 50 are needed. Fix: give flight logs with airborne stretches")
    for i, s in enumerate(samples):
        s['t_boot'] = s['t'] + 1.0e4 * i
    eval_fds = [fds[p] for p in eval_paths]
    horizons = sorted(set(pc['horizons']) | {pc['horizon']})
    nominal_done = False
    for conv in conventions:
        log(f'[{conv}] simulator sensitivities ...')
        wsim = WindowSimulator(rpath, conv, pc['warmup'])
        sens = F.thrust_table(wsim, fc, conv)
        thr = F.fit_thrust(samples, cmap, 'flap_frequency', sens['alpha_curve'], fc['delays'])
        nominal_upu = cmap.specs['flap_frequency'].us_per_unit
        f0 = F.hover_offset(samples, cmap, 'flap_frequency', sens['alpha_curve'], nominal_upu, thr['delay_s'])
        f_typ = f0 + float(np.median(np.concatenate([x['fd'].pwm_at(x['t'])[:, cmap.specs['flap_frequency'].channel]
                                                      for x in samples]) * -1 + thr['stop_us'])) / nominal_upu
        lo, hi = wsim.robot.cranks[0].frequency_range_hz
        f_typ = min(max(f_typ, lo), hi)
        # servo sensitivities and the fitted model's windows: from a snapshot at the fitted model's median frequency
        fitted = WindowSimulator(rpath, conv, pc['warmup'], warmup_hz=f_typ)
        sens.update(F.servo_sensitivities(fitted, fc, f_typ, conv))
        names, B = sens['servo_commands'], sens['B']
        rot = F.fit_rotation(samples, cmap, names, B, fc['delays'])
        g, u0 = F.authority_and_trim(rot['M'], rot['c'], B)
        k = F.channel_gains(rot['M'], B)
        boot = F.bootstrap_rotation(rot, B, np.concatenate([s['t_boot'] for s in samples]), fc['block'],
                                    fc['bootstrap'])
        u_sim0 = -np.linalg.pinv(B) @ sens['omega_dot_zero']
        f0_boot = _bootstrap_f0(samples, cmap, sens['alpha_curve'], nominal_upu, thr['delay_s'], fc)
        motor = {'joint': 'flap_frequency', 'us_per_hz': nominal_upu, 'f0_hz': f0, 'min_gain': fc['min_gain']}
        rd = wsim.robot
        br = fitted_bridge(bridge_raw['bridge'], names, k, u0, u_sim0, motor, rd.frequency_band_hz)
        conv_dir = out_dir if conv == conventions[0] else out_dir / conv
        conv_dir.mkdir(parents=True, exist_ok=True)
        robot_out = copy.deepcopy(base_raw)
        robot_out['robot']['name'] = f"{base_raw['robot']['name']}_fitted"
        robot_out['robot']['description'] = (f"{base_raw['robot']['name']} with PWM maps fitted to real flights "
                                             f"(bridge.yaml beside this file; flap identify flight)")
        (conv_dir / 'robot.yaml').write_text('# Written by `flap identify flight` (docs/sim_to_real.md).\n'
                                             + yaml.safe_dump(robot_out, sort_keys=False))
        (conv_dir / 'bridge.yaml').write_text('# Written by `flap identify flight`: the PWM maps fitted to real '
                                              'flights (docs/sim_to_real.md).\n'
                                              + yaml.safe_dump({'bridge': br}, sort_keys=False))
        fitted_map = ChannelMap.from_config(conv_dir / 'bridge.yaml')
        delays = {n: float(d) for n, d in zip(names, rot['delays'])}
        delays['flap_frequency'] = thr['delay_s']
        entry = {
            'strip_velocity': conv,
            'sim_sensitivity_rad_s2_per_rad': {n: B[:, j].tolist() for j, n in enumerate(names)},
            'sim_sensitivity_at_hz': sens['f_hz'],
            'sim_trim_rad': dict(zip(names, u_sim0.tolist())),
            'sim_omega_dot_zero_command_rad_s2': sens['omega_dot_zero'].tolist(),
            'sim_thrust_accel_m_s2': dict(zip([f'{f:.3f}' for f in sens['thrust_f_hz']],
                                              [float(a) for a in sens['thrust_alpha_m_s2']])),
            'real_M_rad_s2_per_rad': rot['M'].tolist(), 'real_damping_1_s': rot['D'].tolist(),
            'rotation_fit_r2': rot['r2'],
            'channel_gain': {n: {'value': float(k[j]), 'std': float(boot.get('k_std', [math.nan] * 3)[j])}
                             for j, n in enumerate(names)},
            'axis_authority': {a: {'value': float(g[i]), 'std': float(boot.get('g_std', [math.nan] * 3)[i])}
                               for i, a in enumerate('xyz')},
            'trim_rad': {n: {'value': float(u0[j]), 'std': float(boot.get('u0_std', [math.nan] * 3)[j])}
                         for j, n in enumerate(names)},
            'delays_s': {n: {'value': v} for n, v in delays.items()},
            'motor_map': {'us_per_hz': nominal_upu, 'f0_hz': f0, 'f0_std_hz': f0_boot,
                          'free_fit': {'f0_hz': thr['f0_hz'], 'us_per_hz': thr['us_per_hz'],
                                       'std': np.sqrt(np.abs(np.diag(thr['cov']))).tolist(),
                                       'rms_m_s2': thr['rms_m_s2'], 'alpha_std_m_s2': thr['alpha_std_m_s2']},
                          'pwm_to_hz': {str(u): f0 + (thr['stop_us'] - u) / nominal_upu for u in (900, 1200, 1500)}},
            'prediction': {},
        }
        (conv_dir / 'identify.json').write_text(json.dumps(entry, indent=2) + '\n')
        for fd in eval_fds:
            name = Path(fd.source).stem
            spacing = max(pc['window_spacing'], _spacing_for(fd, eval_windows, max(horizons)))
            log(f'[{conv}] predicting {name} (windows {spacing:.2f} s apart) ...')
            res = predict_flight(None, fd, fitted_map, horizons, spacing, delays, wsim=fitted)
            summ = summarize(res, pc['horizon'])
            plot_prediction(res, conv_dir / f'predict_{name}.png', f'{name} (fitted, {conv})', pc['horizon'])
            entry['prediction'][name] = {'fitted': summ}
            if not nominal_done:
                res0 = predict_flight(None, fd, cmap, horizons, spacing, {}, wsim=wsim)
                entry['prediction'][name]['nominal'] = summarize(res0, pc['horizon'])
                plot_prediction(res0, conv_dir / f'predict_{name}_nominal.png', f'{name} (nominal maps, {conv})',
                                pc['horizon'])
        nominal_done = True
        (conv_dir / 'identify.json').write_text(json.dumps(entry, indent=2) + '\n')
        result['conventions'][conv] = entry
        log(f'[{conv}] gains {np.round(k, 3).tolist()}, trims {np.round(u0, 3).tolist()} rad, delays {delays}, '
            f'motor f0 {f0:.2f} Hz')
    if closed_loop and eval_fds:
        from .closed_loop import replay_closed_loop
        conv = conventions[0]
        cl = replay_closed_loop(out_dir / 'robot.yaml', eval_fds[0], out_dir, conv, log=log)
        result['closed_loop'] = cl
    (out_dir / 'report.json').write_text(json.dumps(result, indent=2, default=float) + '\n')
    from .report import write_report
    write_report(result, out_dir)
    return result


def _bootstrap_f0(samples, cmap, alpha_curve, us_per_hz, delay_s, fc) -> float:
    """Std (Hz) of the hover offset f0 over block-bootstrap resamples of the fit samples."""
    from .fit import hover_offset
    rng = np.random.default_rng(0)
    blocks = []
    for s in samples:
        b = np.floor((s['t'] - s['t'].min()) / fc['block']).astype(int)
        blocks += [{'t': s['t'][b == i], 'alpha': s['alpha'][b == i], 'fd': s['fd']} for i in np.unique(b)]
    n = min(fc['bootstrap'], 50)        # each resample solves a root over all samples
    vals = [hover_offset([blocks[i] for i in rng.integers(0, len(blocks), len(blocks))], cmap, 'flap_frequency',
                         alpha_curve, us_per_hz, delay_s) for _ in range(n)]
    return float(np.std(vals)) if vals else math.nan


def _bridge_path():
    from flap_bridge.config import BRIDGE_CONFIG
    from flap_msgs_py.config import config_path
    return config_path(BRIDGE_CONFIG)


def _spacing_for(fd, n_windows: int, longest: float) -> float:
    """Window spacing (s) that gives about n_windows windows over the flight's airborne segments."""
    usable = sum(max(b - a - longest, 0.0) for a, b in fd.segments)
    return usable / max(n_windows, 1)


def main(argv: list[str] | None = None) -> int:
    from flap_msgs_py.errors import report_errors
    from .settings import identify_config
    ap = argparse.ArgumentParser(prog='flap identify flight', description='fit the PWM maps, delays and authority '
                                 'of a robot to real flight logs; write DIR/robot.yaml, bridge.yaml and a report')
    ap.add_argument('flights', nargs='+', help='flight logs (.mat); all but the last are fitted, the last evaluated '
                                               '(one log: both)')
    ap.add_argument('--out', required=True, help='output folder')
    ap.add_argument('--robot', default='default', help='base robot (name or YAML)')
    ap.add_argument('--eval', nargs='*', default=None, help='evaluation logs (default: the last flight given)')
    ap.add_argument('--eval-windows', type=int, default=40, help='about this many prediction windows per '
                                                                 'evaluation log (cost: ~1 s of simulation each)')
    ap.add_argument('--strip-velocity', default='both', choices=('both',) + CONVENTIONS,
                    help="which strip-velocity conventions (config/aero.yaml) to fit and compare")
    ap.add_argument('--no-closed-loop', action='store_true', help='skip the closed-loop replay')
    ap.add_argument('--config', default=None, help='settings file in the form of config/identify.yaml (default: it)')
    args = ap.parse_args(argv)

    def run():
        fl = [Path(f) for f in args.flights]
        fit_paths = fl[:-1] if len(fl) > 1 and args.eval is None else fl
        eval_paths = [Path(f) for f in args.eval] if args.eval is not None else fl[-1:]
        conv = CONVENTIONS if args.strip_velocity == 'both' else (args.strip_velocity,)
        res = identify(fit_paths, eval_paths, args.robot, Path(args.out), identify_config(args.config), args.eval_windows, conv,
                       closed_loop=not args.no_closed_loop)
        print(f'wrote {args.out}/robot.yaml, bridge.yaml, identify.json, report.md')
        return 0 if res else 2
    return report_errors('flap identify flight', run)


if __name__ == '__main__':
    sys.exit(main())
