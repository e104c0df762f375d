"""The markdown report of `flap identify flight` (DIR/report.md) from its result dict."""
from __future__ import annotations

from pathlib import Path


def _pm(d: dict, fmt: str = '.3f') -> str:
    v, s = d.get('value'), d.get('std')
    return f'{v:{fmt}}' + (f' +- {s:{fmt}}' if s is not None and s == s else '')


def write_report(result: dict, out_dir: Path) -> Path:
    L = ['# Identification from real flights', '',
         f"Base robot: `{result['robot_base']}`. Fitted on: "
         + ', '.join(f'`{Path(p).name}`' for p in result['fit_flights'])
         + '; evaluated on: ' + ', '.join(f'`{Path(p).name}`' for p in result['eval_flights']) + '.', '',
         'Uncertainties: standard deviation over block-bootstrap resamples of the fit samples '
         '(config/identify.yaml fit.block, fit.bootstrap).', '', '## Data', '']
    for name, i in result['data_issues'].items():
        L.append(f"- `{name}`: {i['rows']} rows, {i['distinct_samples']} distinct mocap samples, "
                 f"{i['non_finite_rows']} non-finite and {i['non_rotation_rows']} non-rotation rows dropped, "
                 f"{len(i['gaps'])} gaps, airborne segments {i['airborne_segments_s']}")
    best = None
    for conv, e in result['conventions'].items():
        L += ['', f'## Strip velocity `{conv}`', '',
              f"Rotation fit R^2 {e['rotation_fit_r2']:.3f}.", '',
              '| channel | gain k (real / sim authority) | trim (rad) | delay (s) |', '|---|---|---|---|']
        for n in e['channel_gain']:
            L.append(f"| {n} | {_pm(e['channel_gain'][n])} | {_pm(e['trim_rad'][n])} | "
                     f"{e['delays_s'][n]['value']:.3f} |")
        mm = e['motor_map']
        ff = mm['free_fit']
        L += ['', f"Motor: f = {mm['f0_hz']:.2f} +- {mm.get('f0_std_hz', float('nan')):.2f} Hz + (2100 us - PWM) / {mm['us_per_hz']:g} us/Hz (slope nominal, "
                  f"offset from thrust = weight on average); PWM 900/1200/1500 us -> "
                  + ' / '.join(f'{v:.2f}' for v in mm['pwm_to_hz'].values()) + ' Hz. '
                  f"A free fit of offset and slope gives {ff['f0_hz']:.2f} +- {ff['std'][0]:.2f} Hz and "
                  f"{ff['us_per_hz']:.0f} +- {ff['std'][1]:.0f} us/Hz, residual {ff['rms_m_s2']:.2f} m/s^2 against "
                  f"a spread of {ff['alpha_std_m_s2']:.2f} m/s^2: the logs do not identify the slope.",
              '', 'Axis authority (real / simulated angular acceleration per command, x y z): '
              + ', '.join(_pm(v) for v in e['axis_authority'].values()) + '.', '',
              '| flight | model | horizon (s) | rate RMSE model / constant / zero command (rad/s) | '
              'attitude RMSE model / constant / zero command (rad) | windows |', '|---|---|---|---|---|---|']
        for flight, p in e['prediction'].items():
            for which, s in p.items():
                for row in s['per_horizon']:
                    L.append(f"| {flight} | {which} | {row['horizon_s']:g} | {row['rate_rmse_model']:.3f} / "
                             f"{row['rate_rmse_constant']:.3f} / {row['rate_rmse_zero_command']:.3f} | "
                             f"{row['att_rmse_model']:.4f} / {row['att_rmse_constant']:.4f} / "
                             f"{row['att_rmse_zero_command']:.4f} | {s['n_windows']} |")
                r = next(x for x in s['per_horizon'] if x['horizon_s'] == s['horizon_s'])
                L.append(f"| | | mean rate error x y z at {s['horizon_s']:g} s | "
                         + ' / '.join(f"{v:+.2f}" for v in r['rate_bias_model']) + ' (model) | '
                         + ' / '.join(f"{v:+.2f}" for v in r['rate_bias_constant']) + ' (constant) | |')
                if which == 'fitted' and (best is None or s['rate_rmse_model'] < best[1]):
                    best = (conv, s['rate_rmse_model'])
        sub = '' if conv == next(iter(result['conventions'])) else f'{conv}/'
        for flight in e['prediction']:
            L += ['', f'![prediction]({sub}predict_{flight}.png)']
    if best is not None and len(result['conventions']) > 1:
        figs = ', '.join(f"`{c}` {next(iter(e['prediction'].values()))['fitted']['rate_rmse_model']:.3f} rad/s"
                         for c, e in result['conventions'].items() if e['prediction'])
        L += ['', f'Strip velocity: body-rate RMSE of the fitted model at the report horizon: {figs}; '
                  f'`{best[0]}` predicts the real robot better.']
    cl = result.get('closed_loop')
    if cl:
        L += ['', '## Closed-loop replay', '',
              f"`{Path(cl['flight']).name}` segment {cl['segment_s'][0]:.2f}..{cl['segment_s'][1]:.2f} s, "
              f"{cl['controller']} in the fitted simulator: ended `{cl['end_reason']}` after {cl['sim_time_s']:.2f} s "
              f"({cl['end_detail']}). Roll/pitch/yaw RMS real {', '.join(f'{x:.3f}' for x in cl['rpy_rms_real_rad'])}"
              f" rad, simulated {', '.join(f'{x:.3f}' for x in cl['rpy_rms_sim_rad'])} rad; "
              f"{cl['saturated_channel_samples']} channel samples at a PWM limit.", '',
              f"![closed loop]({cl['plot']})"]
    path = out_dir / 'report.md'
    path.write_text('\n'.join(L) + '\n')
    return path
