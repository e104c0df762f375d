"""trim: mean thrust and torques against frequency at zero bias; the hover frequency where the mean
thrust (body-Z aerodynamic force) equals the weight, and the controller band around it
(f_hover - band_below .. f_hover + band_above, docs/model.md section 1), written back as a config snippet.

The snippet is written to DIR/trim.yaml and (with --write-config) stored in the robot
config's `flight:` block (f_hover, frequency_band), which the controllers read. Only the default
strip velocity (strip_point) writes the robot config: the authors' `wing_com_plus_offset`
convention is for comparison with the published figures only.
"""
from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import yaml

from .context import StudyContext
from .params import frequency_grid
from .wrench import WRENCH_COLUMNS, wrench_row

# the split of the mean thrust by blade-element term (docs/model.md section 2): translational lift + drag,
# rotational, added mass
COMPONENT_NAMES = ('translational', 'rotational', 'added_mass')


def build(ctx: StudyContext):
    p = ctx.params['trim']
    freqs = frequency_grid(p['freq_min_hz'], p['freq_max_hz'], p['freq_step_hz'])
    return [ctx.spec(i, f'{f:g}Hz', f, params={'case': 'zero_bias'}, components=True) for i, f in enumerate(freqs)]


def extend_until_weight(ctx: StudyContext, results) -> list:
    """More cases above the grid (same step, up to search_max_hz) while the thrust stays below the
    weight, so robots that hover above the report range (e.g. the hummingbird) still get f_hover."""
    from .core import CaseResult, run_cases
    p = ctx.params['trim']
    done = [r for r in results if isinstance(r, CaseResult)]
    if not done or any(float(np.mean(r.force_N[:, 2])) >= ctx.robot.weight_N for r in done):
        return []
    top = max(r.spec.freq_hz for r in results)
    freqs = frequency_grid(top + p['freq_step_hz'], p['search_max_hz'], p['freq_step_hz']) \
        if top + p['freq_step_hz'] <= p['search_max_hz'] else []
    extra = []
    batch = max(1, ctx.jobs or 2)
    for k in range(0, len(freqs), batch):
        specs = [ctx.spec(len(results) + len(extra) + i, f'{f:g}Hz', f, params={'case': 'zero_bias'}, components=True)
                 for i, f in enumerate(freqs[k:k + batch])]
        got = run_cases(specs, jobs=ctx.jobs, progress=ctx.progress, desc='trim (extending)')
        extra += got
        if not any(isinstance(r, CaseResult) for r in got):
            break   # every case of this batch failed: going higher will not help
        if any(isinstance(r, CaseResult) and float(np.mean(r.force_N[:, 2])) >= ctx.robot.weight_N for r in got):
            break
    return extra


def reduce(ctx: StudyContext, results):
    cols = ['freq_hz'] + WRENCH_COLUMNS + ['weight_N', 'thrust_over_weight'] + [f'thrust_{c}_N' for c in COMPONENT_NAMES]
    rows = []
    for res in results:
        row = {'freq_hz': res.spec.freq_hz}
        row.update(wrench_row(res))
        for c in COMPONENT_NAMES:
            if c in res.components_N:
                row[f'thrust_{c}_N'] = float(np.mean(res.components_N[c][:, 2]))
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
        'band_below': p['band_below_hz'],
        'band_above': p['band_above_hz'],
        'weight': round(ctx.robot.weight_N, 6),
        'strip_velocity': ctx.strip_velocity,
        'found_by': command,
        'date_utc': datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%MZ'),
    }}


def write_flight_block(robot_config: Path, snippet: dict) -> Path:
    """Store f_hover and the band in the robot config's `flight:` block (robot.flight), in place.

    Only that block is rewritten (its lines, with a comment saying how it was found); every other
    line of the file, comments included, is kept. The result is read back through the robot schema,
    and the file is restored if it no longer loads.
    """
    import re

    from ..robot import load_robot

    path = Path(robot_config)
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if re.match(r'^(\s+)flight:\s*(#.*)?$', ln)), None)
    if start is None:
        raise ValueError(f'{path}: no robot.flight block to store the trim in. Fix: add flight: with f_hover '
                         'and frequency_band (see config/robot.yaml)')
    indent = len(lines[start]) - len(lines[start].lstrip())
    end = start + 1
    while end < len(lines):
        ln = lines[end]
        if ln.strip() and (len(ln) - len(ln.lstrip())) <= indent:
            break
        end += 1
    # keep trailing blank lines / comments that belong to what follows
    while end > start + 1 and not lines[end - 1].strip():
        end -= 1
    t = snippet['trim']
    pad = ' ' * (indent + 2)
    block = [
        f"{pad}# Found by the trim study ({t['found_by']}): mean thrust = weight\n",
        f"{pad}# ({t['weight']:.6g} N) at zero bias, body fixed, strip velocity {t['strip_velocity']}.\n",
        f"{pad}# Band = f_hover - {t['band_below']:g} .. f_hover + {t['band_above']:g} Hz (docs/model.md section 1).\n",
        f"{pad}f_hover: {t['f_hover']:.3f} Hz\n",
        f"{pad}frequency_band: [{t['frequency_band'][0]:.3f}, {t['frequency_band'][1]:.3f}]     # Hz\n",
    ]
    new_text = ''.join(lines[:start + 1] + block + lines[end:])
    path.write_text(new_text)
    try:
        r = load_robot(path)
        if abs(r.f_hover_hz - t['f_hover']) > 1e-6:
            raise ValueError(f'{path}: f_hover reads back as {r.f_hover_hz}, expected {t["f_hover"]}')
    except Exception:
        path.write_text(text)
        raise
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
    for c, color in zip(COMPONENT_NAMES, ('C3', 'C4', 'C5')):
        if all(f'thrust_{c}_N' in r for r in rows):
            ax.plot(f, [r[f'thrust_{c}_N'] for r in rows], ls='-.', color=color, lw=1.2, label=f'thrust: {c} part')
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
    ax.set_ylabel("torque about the robot's centre of mass [N m]")
    ax.set_title('mean torques (band: mean +- upsilon [sqrt(N m s)])')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f'trim - robot {ctx.robot.name}, strip velocity {ctx.strip_velocity}', fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def thrust_table(rows, weight_N: float) -> str:
    lines = [f'{"freq_Hz":>8} {"thrust_N":>10} {"weight_N":>9} {"T/W":>6} {"transl_N":>9} {"rot_N":>8} {"addmass_N":>9}']
    for r in rows:
        parts = ' '.join(f'{r.get(f"thrust_{c}_N", float("nan")):{w}.4f}' for c, w in zip(COMPONENT_NAMES, (9, 8, 9)))
        lines.append(f'{r["freq_hz"]:8.1f} {r["force_z_N"]:10.4f} {weight_N:9.4f} {r["force_z_N"] / weight_N:6.2f} {parts}')
    return '\n'.join(lines)


__all__ = ['build', 'reduce', 'plot', 'hover_frequency', 'trim_snippet', 'write_flight_block', 'thrust_table']
