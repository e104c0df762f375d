"""Cycle-averaged wrench studies: averaged_wrench (9 wing-bias cases), rudder_wrench (7 rudder
cases), free_flow (+-X, +-Y of the body) and the shared reduction and plot.

For each case and frequency the robot flaps with its body held fixed; after settling, the total
aerodynamic force and torque on the body (body frame FLU, about the robot's centre of mass) are averaged over
whole cycles, and each component's oscillation statistic upsilon (docs/model.md section 5) is computed
over the same window. Plots show the mean curves with a band mean +- upsilon (as the paper draws
them; upsilon has units sqrt(N s) resp. sqrt(N m s), so the band shows the oscillation's size, not
a confidence interval).
"""
from __future__ import annotations

import math

import numpy as np

from flap_msgs_py.contract import JOINT_WING_BIAS_LEFT, JOINT_WING_BIAS_RIGHT

from .context import StudyContext, bias_from_commands
from .params import FREE_FLOW_DIRECTIONS, sweep_frequencies
from .signals import upsilon

AXES = ('x', 'y', 'z')
WRENCH_COLUMNS = ([f'force_{a}_N' for a in AXES] + [f'torque_{a}_Nm' for a in AXES]
                  + [f'upsilon_force_{a}_sqrtNs' for a in AXES] + [f'upsilon_torque_{a}_sqrtNms' for a in AXES])


def wrench_row(res) -> dict:
    """Mean force/torque and their upsilon over the case's averaging window."""
    row = {}
    for i, a in enumerate(AXES):
        row[f'force_{a}_N'] = float(np.mean(res.force_N[:, i]))
        row[f'torque_{a}_Nm'] = float(np.mean(res.torque_Nm[:, i]))
        row[f'upsilon_force_{a}_sqrtNs'] = upsilon(res.force_N[:, i], res.dt_s)
        row[f'upsilon_torque_{a}_sqrtNms'] = upsilon(res.torque_Nm[:, i], res.dt_s)
    return row


def _band_above(ctx: StudyContext) -> float:
    return ctx.params['trim']['band_above_hz']


def _freqs(ctx: StudyContext, section: str) -> np.ndarray:
    return sweep_frequencies(ctx.params, ctx.params[section]['freq_step_hz'], ctx.robot.f_hover_hz, _band_above(ctx))


# ------------------------------------------------------------------------------------------ builders
def build_averaged_wrench(ctx: StudyContext):
    if not ctx.robot.has_bias:
        raise SystemExit(f'flap study averaged_wrench: robot {ctx.robot.name!r} has no wing-bias servos '
                         f'({JOINT_WING_BIAS_LEFT}, {JOINT_WING_BIAS_RIGHT})')
    p = ctx.params['averaged_wrench']
    specs, i = [], 0
    letters = 'abcdefghijklmnopqrstuvwxyz'
    n_case = 0
    for pitch in sorted(p['pitch_commands'], reverse=True):
        for yaw in p['yaw_commands']:
            left, right = bias_from_commands(pitch, yaw, ctx.robot.bias_limit_rad)
            name = letters[n_case] if n_case < len(letters) else f'c{n_case}'
            n_case += 1
            for f in _freqs(ctx, 'averaged_wrench'):
                specs.append(ctx.spec(i, f'{name}_{f:g}Hz', f, bias_left_rad=left, bias_right_rad=right,
                                      params={'case': name, 'pitch_cmd_rad': pitch, 'yaw_cmd_rad': yaw,
                                              'bias_left_rad': left, 'bias_right_rad': right}))
                i += 1
    return specs


def build_rudder_wrench(ctx: StudyContext):
    if not ctx.robot.has_rudder:
        raise SystemExit(f'flap study rudder_wrench: robot {ctx.robot.name!r} has no rudder joint')
    p = ctx.params['rudder_wrench']
    lo, hi = ctx.robot.rudder_range_rad or (-math.inf, math.inf)
    clipped = [r for r in p['roll_commands'] if not lo <= r <= hi]
    if clipped:
        ctx.notes.append(f'roll commands {[round(math.degrees(r), 1) for r in clipped]} deg lie outside the rudder '
                         f'servo range [{math.degrees(lo):.1f}, {math.degrees(hi):.1f}] deg of robot {ctx.robot.name}: '
                         f'the servo holds them at the limit (their curves equal the limit case)')
    specs, i = [], 0
    for r in p['roll_commands']:
        for f in _freqs(ctx, 'rudder_wrench'):
            deg = math.degrees(r)
            specs.append(ctx.spec(i, f'roll{deg:+.1f}deg_{f:g}Hz', f, rudder_rad=float(r),
                                  params={'case': f'roll{deg:+.1f}deg', 'roll_cmd_rad': r}))
            i += 1
    return specs


def build_free_flow(ctx: StudyContext):
    p = ctx.params['free_flow']
    specs, i = [], 0
    cases = [('none', (0.0, 0.0, 0.0))] + [(d, FREE_FLOW_DIRECTIONS[d]) for d in p['directions']]
    for name, unit in cases:
        wind = tuple(p['speed'] * np.asarray(unit, dtype=float))
        for f in _freqs(ctx, 'free_flow'):
            specs.append(ctx.spec(i, f'{name}_{f:g}Hz', f, wind_world_mps=wind,
                                  params={'case': name, 'flow_x_mps': wind[0], 'flow_y_mps': wind[1],
                                          'flow_z_mps': wind[2]}))
            i += 1
    return specs


# ------------------------------------------------------------------------------------------ reduce
def reduce_wrench(ctx: StudyContext, results, extra_cols: list[str]):
    cols = ['case'] + extra_cols + ['freq_hz'] + WRENCH_COLUMNS
    rows = []
    for res in results:
        row = {k: v for k, v in res.spec.params.items()}
        row['freq_hz'] = res.spec.freq_hz
        row.update(wrench_row(res))
        rows.append(row)
    return cols, rows


def plot_wrench(ctx: StudyContext, rows, path, title: str, case_key: str = 'case', weight_line: bool = True):
    """2 x 3 grid: mean force (N) and torque (N m) components vs frequency, one curve per case with
    a mean +- upsilon band."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    cases = list(dict.fromkeys(r[case_key] for r in rows))
    cmap = plt.get_cmap('tab10' if len(cases) <= 10 else 'tab20')
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5), sharex=True)
    for j, (kind, unit, ucol) in enumerate((('force', 'N', 'sqrtNs'), ('torque', 'Nm', 'sqrtNms'))):
        for k, a in enumerate(AXES):
            ax = axes[j, k]
            for ci, c in enumerate(cases):
                rs = [r for r in rows if r[case_key] == c]
                f = np.array([r['freq_hz'] for r in rs])
                m = np.array([r[f'{kind}_{a}_{unit}'] for r in rs])
                u = np.array([r[f'upsilon_{kind}_{a}_{ucol}'] for r in rs])
                ax.plot(f, m, '-o', ms=3, color=cmap(ci), label=str(c))
                ax.fill_between(f, m - u, m + u, color=cmap(ci), alpha=0.10, lw=0)
            if kind == 'force' and a == 'z' and weight_line:
                ax.axhline(ctx.robot.weight_N, color='k', ls='--', lw=1, label=f'weight {ctx.robot.weight_N:.3f} N')
            if ctx.robot.f_hover_hz:
                ax.axvline(ctx.robot.f_hover_hz, color='grey', ls=':', lw=1)
            ax.axhline(0.0, color='k', lw=0.5)
            ax.set_title(f'mean {kind} {a} (body)')
            ax.set_ylabel(f'{kind}_{a} [{"N" if kind == "force" else "N m"}]')
            ax.grid(alpha=0.3)
            if j == 1:
                ax.set_xlabel('flapping frequency [Hz]')
    axes[0, 0].legend(fontsize=7, ncol=2)
    axes[0, 2].legend(fontsize=7, loc='upper left')
    notes = [n for n in ctx.notes if 'rudder servo range' in n]
    fig.suptitle(f'{title} - robot {ctx.robot.name}, strip velocity {ctx.strip_velocity}; '
                 f'band = mean +- upsilon [sqrt(N s), sqrt(N m s)]' + (f'\n{notes[0]}' if notes else ''), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
