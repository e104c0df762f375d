"""trim: mean thrust and torques against frequency at zero bias; the hover frequency where the mean
thrust (body-Z aerodynamic force) equals the weight, and the controller band around it
(f_hover - band_below .. f_hover + band_above, MODEL.md section 1), written back as a config snippet.

The snippet (DIR/trim.yaml) has the robot config's `trim:` shape; `--write-config` (the default for
the default strip velocity) also stores it in the robot's trim file config/robots/<robot>_trim.yaml,
which the robot description reads. The authors' `wing_com_plus_offset` convention never overwrites
the robot's trim (it is for comparison with the published figures only).
"""
from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import yaml

from .context import StudyContext
from .params import frequency_grid
from .wrench import WRENCH_COLUMNS, wrench_row


def build(ctx: StudyContext):
    p = ctx.params['trim']
    freqs = frequency_grid(p['freq_min_hz'], p['freq_max_hz'], p['freq_step_hz'])
    return [ctx.spec(i, f'{f:g}Hz', f, params={'case': 'zero_bias'}) for i, f in enumerate(freqs)]


def reduce(ctx: StudyContext, results):
    cols = ['freq_hz'] + WRENCH_COLUMNS + ['weight_N', 'thrust_over_weight']
    rows = []
    for res in results:
        row = {'freq_hz': res.spec.freq_hz}
        row.update(wrench_row(res))
        row['weight_N'] = ctx.robot.weight_N
        row['thrust_over_weight'] = row['force_z_N'] / ctx.robot.weight_N
        rows.append(row)
    return cols, rows


def hover_frequency(freqs_hz, thrust_N, weight_N) -> float | None:
    """Lowest frequency (Hz) where thrust rises through the weight, by linear interpolation between
    grid points; None when thrust stays below (or starts above) the weight on the grid."""
    f = np.asarray(freqs_hz, dtype=float)
    T = np.asarray(thrust_N, dtype=float)
    over = T >= weight_N
    for k in range(1, len(f)):
        if over[k] and not over[k - 1]:
            return float(f[k - 1] + (weight_N - T[k - 1]) * (f[k] - f[k - 1]) / (T[k] - T[k - 1]))
    return None


def trim_snippet(ctx: StudyContext, rows, command: str) -> dict:
    p = ctx.params['trim']
    f_hover = hover_frequency([r['freq_hz'] for r in rows], [r['force_z_N'] for r in rows], ctx.robot.weight_N)
    if f_hover is None:
        return {}
    band = [round(f_hover - p['band_below_hz'], 3), round(f_hover + p['band_above_hz'], 3)]
    return {'trim': {
        'f_hover': round(f_hover, 3),
        'frequency_band': band,
        'weight': round(ctx.robot.weight_N, 6),
        'strip_velocity': ctx.strip_velocity,
        'found_by': command,
        'date_utc': datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%MZ'),
    }}


def trim_file_for(robot_config_path: str) -> Path:
    """config/robots/<robot>.yaml -> config/robots/<robot>_trim.yaml."""
    p = Path(robot_config_path)
    return p.with_name(p.stem + '_trim.yaml')


def write_trim(path: Path, snippet: dict) -> Path:
    header = ('# Written by `flap study trim` (flap_sim.studies.trim): the hover frequency where the mean\n'
              '# thrust equals the weight at zero bias, body fixed, and the controller band\n'
              '# f_hover - 2 .. f_hover + 4 Hz (MODEL.md section 1). Units: f_hover Hz, frequency_band Hz,\n'
              '# weight N. Rerun the study instead of editing by hand.\n')
    path.write_text(header + yaml.safe_dump(snippet, sort_keys=False))
    return path


def plot(ctx: StudyContext, rows, snippet, path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    f = np.array([r['freq_hz'] for r in rows])
    fig, axes = plt.subplots(1, 2, figsize=(14, 5))
    T = np.array([r['force_z_N'] for r in rows])
    uT = np.array([r['upsilon_force_z_sqrtNs'] for r in rows])
    ax = axes[0]
    ax.plot(f, T, 'o-', label='mean thrust (body z force)')
    ax.fill_between(f, T - uT, T + uT, alpha=0.15, label='mean +- upsilon [sqrt(N s)]')
    for a, c in (('x', 'C1'), ('y', 'C2')):
        ax.plot(f, [r[f'force_{a}_N'] for r in rows], '.--', color=c, lw=0.8, label=f'mean force {a}')
    ax.axhline(ctx.robot.weight_N, color='k', ls='--', label=f'weight {ctx.robot.weight_N:.4f} N')
    if snippet:
        fh = snippet['trim']['f_hover']
        lo, hi = snippet['trim']['frequency_band']
        ax.axvline(fh, color='r', ls=':', label=f'f_hover = {fh:.2f} Hz')
        ax.axvspan(lo, hi, color='r', alpha=0.06, label=f'band {lo:.1f}..{hi:.1f} Hz')
    ax.set_xlabel('flapping frequency [Hz]')
    ax.set_ylabel('force [N]')
    ax.set_title('mean thrust vs weight (zero bias, body fixed)')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes[1]
    for a, c in zip('xyz', ('C0', 'C1', 'C2')):
        m = np.array([r[f'torque_{a}_Nm'] for r in rows])
        u = np.array([r[f'upsilon_torque_{a}_sqrtNms'] for r in rows])
        ax.plot(f, m, 'o-', ms=3, color=c, label=f'mean torque {a}')
        ax.fill_between(f, m - u, m + u, color=c, alpha=0.1)
    ax.axhline(0, color='k', lw=0.5)
    ax.set_xlabel('flapping frequency [Hz]')
    ax.set_ylabel('torque about the body origin [N m]')
    ax.set_title('mean torques (band: mean +- upsilon [sqrt(N m s)])')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f'trim - robot {ctx.robot.name}, strip velocity {ctx.strip_velocity}', fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def thrust_table(rows, weight_N: float) -> str:
    lines = [f'{"freq_Hz":>8} {"thrust_N":>10} {"weight_N":>9} {"T/W":>6}']
    for r in rows:
        lines.append(f'{r["freq_hz"]:8.1f} {r["force_z_N"]:10.4f} {weight_N:9.4f} {r["force_z_N"] / weight_N:6.2f}')
    return '\n'.join(lines)


__all__ = ['build', 'reduce', 'plot', 'hover_frequency', 'trim_snippet', 'write_trim', 'trim_file_for',
           'thrust_table']
