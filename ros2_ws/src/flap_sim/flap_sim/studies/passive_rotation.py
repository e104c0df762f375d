"""passive_rotation: stroke and passive pitch angles over cycles.

The paper's cases (k = 0.025 N m/rad): 10 Hz, 15 Hz, and 15 Hz with a 3 m/s side wind (world +Y, in
the stroke plane of the upright robot, whose stroke axis is world Z), plus the same at the robot's
hover frequency. Per case: the time series of the last `cycles_shown` cycles (CSV), and a summary in
NAME_summary.csv per wing: the pitch deviation's maximum and minimum (a side wind makes the two
half-strokes unequal), half its peak-to-peak, its lag behind the stroke angle (signals.pitch_lag),
the fraction of the period the hinge sits at a stopper, and the paper's extremes where given.
"""
from __future__ import annotations

import math

import numpy as np

from .context import StudyContext
from .signals import pitch_lag


def build(ctx: StudyContext):
    p = ctx.params['passive_rotation']
    k = p['spring_stiffness']
    for wing, kw in ctx.robot.spring_stiffness.items():
        if kw is not None and not math.isclose(kw, k, rel_tol=1e-6):
            ctx.notes.append(f'wing {wing} spring {kw} N m/rad differs from the study k = {k} N m/rad '
                             f'(the robot config sets it)')
    cases = [(c['freq_hz'], tuple(c['wind_mps']), 'paper', c) for c in p['cases']]
    if p['at_hover']:
        if ctx.robot.f_hover_hz is None:
            ctx.notes.append('robot has no f_hover yet: run `flap study trim` first; hover cases skipped')
        else:
            winds = list(dict.fromkeys(tuple(c['wind_mps']) for c in p['cases']))
            cases += [(ctx.robot.f_hover_hz, w, 'hover', {}) for w in winds]
    specs = []
    n_shown = p['cycles_shown']
    for i, (f, w, kind, c) in enumerate(cases):
        label = case_label(f, w) + ('_hover' if kind == 'hover' else '')
        specs.append(ctx.spec(i, label, f, wind_world_mps=tuple(float(x) for x in w),
                              average_cycles=max(n_shown, ctx.params['average_cycles']),
                              params={'case': label, 'kind': kind, **wind_columns(w),
                                      'paper_pitch_max_rad': c.get('paper_pitch_max'),
                                      'paper_pitch_min_rad': c.get('paper_pitch_min')}))
    return specs


def case_label(freq_hz: float, wind_mps) -> str:
    """'15Hz', or with a wind '15Hz_wind_y+3mps' (each nonzero component)."""
    parts = ''.join(f'_{a}{v:+g}' for a, v in zip('xyz', wind_mps) if v)
    return f'{freq_hz:g}Hz' + (f'_wind{parts}mps' if parts else '')


def wind_columns(wind_mps) -> dict:
    return {f'wind_{a}_mps': float(v) for a, v in zip('xyz', wind_mps)}


def stopper_fraction(res, wing: str) -> float:
    """Fraction of the averaging window (whole cycles) the hinge sits at or past a stopper."""
    s = res.at_stop.get(wing)
    return float(np.mean(s)) if s is not None and s.size else float('nan')


def summarize(res) -> list[dict]:
    """One row per wing: pitch amplitude and lag against its drive's stroke."""
    rows = []
    f = res.spec.freq_hz
    first = next(iter(res.stroke_rad))
    for wing, dev in res.pitch_dev_rad.items():
        stroke = res.stroke_rad[res.pitch_drive.get(wing) or first]
        lag = pitch_lag(stroke, dev, res.t_s, f, sign=res.pitch_sign.get(wing))
        rows.append({'case': res.spec.label, 'freq_hz': f, **wind_columns(res.spec.wind_world_mps), 'wing': wing,
                     'pitch_max_rad': float(np.max(dev)), 'pitch_min_rad': float(np.min(dev)),
                     'paper_pitch_max_rad': res.spec.params.get('paper_pitch_max_rad'),
                     'paper_pitch_min_rad': res.spec.params.get('paper_pitch_min_rad'),
                     'stop_rad': res.stop_rad.get(wing), 'stopper_fraction': stopper_fraction(res, wing),
                     'pitch_amplitude_rad': lag['amplitude_rad'], 'pitch_amplitude_deg': math.degrees(lag['amplitude_rad']),
                     'pitch_fundamental_rad': lag['fundamental_rad'],
                     'stroke_amplitude_rad': lag['stroke_amplitude_rad'],
                     'pitch_lag_rad': lag['lag_rad'], 'pitch_lag_deg': math.degrees(lag['lag_rad']),
                     'pitch_lag_s': lag['lag_s'], 'pitch_sign': lag['sign']})
    return rows


SUMMARY_COLUMNS = ['case', 'freq_hz', 'wind_x_mps', 'wind_y_mps', 'wind_z_mps', 'wing', 'pitch_max_rad',
                   'pitch_min_rad', 'paper_pitch_max_rad', 'paper_pitch_min_rad', 'stop_rad', 'stopper_fraction',
                   'pitch_amplitude_rad', 'pitch_amplitude_deg', 'pitch_fundamental_rad', 'stroke_amplitude_rad',
                   'pitch_lag_rad', 'pitch_lag_deg', 'pitch_lag_s', 'pitch_sign']


def reduce(ctx: StudyContext, results):
    n_shown = ctx.params['passive_rotation']['cycles_shown']
    wings = list(results[0].pitch_dev_rad)
    drives = list(results[0].stroke_rad)
    cols = (['case', 'freq_hz', 'wind_x_mps', 'wind_y_mps', 'wind_z_mps', 't_s', 'cycle']
            + [f'stroke_{d}_rad' for d in drives] + [f'pitch_{w}_rad' for w in wings]
            + [f'at_stop_{w}' for w in wings])
    rows, summary = [], []
    for res in results:
        f = res.spec.freq_hz
        t = res.t_s
        keep = t > t[-1] - n_shown / f - 1e-9
        t0 = t[keep][0]
        for k in np.flatnonzero(keep):
            row = {'case': res.spec.label, 'freq_hz': f, **wind_columns(res.spec.wind_world_mps),
                   't_s': t[k] - t0, 'cycle': (t[k] - t0) * f}
            row.update({f'at_stop_{w}': int(res.at_stop[w][k]) for w in wings if w in res.at_stop})
            row.update({f'stroke_{d}_rad': res.stroke_rad[d][k] for d in drives})
            row.update({f'pitch_{w}_rad': res.pitch_dev_rad[w][k] for w in wings})
            rows.append(row)
        summary += summarize(res)
    return cols, rows, summary


def plot(ctx: StudyContext, results, summary, path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    n_shown = ctx.params['passive_rotation']['cycles_shown']
    n = len(results)
    fig, axes = plt.subplots(n, 1, figsize=(13, 2.6 * n), squeeze=False)
    for ax, res in zip(axes[:, 0], results):
        f = res.spec.freq_hz
        t = res.t_s
        keep = t > t[-1] - n_shown / f - 1e-9
        cyc = (t[keep] - t[keep][0]) * f
        for d, s in res.stroke_rad.items():
            ax.plot(cyc, np.degrees(s[keep]), 'k-', lw=1.6, label=f'stroke phi ({d})')
        for w, p in res.pitch_dev_rad.items():
            ax.plot(cyc, np.degrees(p[keep]), lw=1.0, label=f'{w} - bias')
        srows = [r for r in summary if r['case'] == res.spec.label]
        txt = ', '.join(f"{r['wing']}: {math.degrees(r['pitch_max_rad']):+.0f}/{math.degrees(r['pitch_min_rad']):+.0f} deg, "
                        f"lag {r['pitch_lag_deg']:.0f} deg, {100 * r['stopper_fraction']:.0f} % at stop"
                        for r in srows[:2])
        ax.set_title(f'{res.spec.label}: {txt}', fontsize=9)
        ax.set_ylabel('angle [deg]')
        ax.axhline(0, color='k', lw=0.4)
        for stop in set(res.stop_rad.values()):
            for sgn in (1, -1):
                ax.axhline(sgn * math.degrees(stop), color='grey', ls='--', lw=0.6)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc='center left', bbox_to_anchor=(1.005, 0.5))
    axes[-1, 0].set_xlabel('flapping cycles')
    fig.suptitle(f'passive rotation - robot {ctx.robot.name}, strip velocity {ctx.strip_velocity}', fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
