"""induced_delay: the wing-tail wake delay and its phase against the flapping frequency (1 Hz steps).

Per frequency (zero bias, body fixed): the cycle-mean induced speed |u_i| at the wings' actuator disk
(m/s), the delay T_d = distance / mean |u_i| with which the tails see it (s, docs/model.md section 3), and
that delay as a phase of the flapping cycle, 360 f T_d (deg). Also the tails' force fundamental:
which harmonic of the stroke frequency dominates the tail force (docs/model.md expects 2).

NAME_summary.csv: the delay against 1/f^2 (the paper's analysis): per frequency T_d, 1/f^2, T_d f^2,
the least-squares line T_d = k / f^2 through the origin and each point's relative residual; the fit
(k, R^2) and the power law T_d ~ f^-n fitted in log-log, beside the paper's exponent
(config/studies.yaml `induced_delay.paper_delay_exponent`).
"""
from __future__ import annotations

import numpy as np

from .context import StudyContext
from .params import sweep_frequencies
from .signals import dominant_harmonic, harmonic_spectrum

COLUMNS = ['freq_hz', 'induced_speed_mean_mps', 'delay_s', 'delay_phase_deg', 'delay_min_s', 'delay_max_s',
           'tail_force_dominant_harmonic', 'tail_force_h1_N', 'tail_force_h2_N']


def build(ctx: StudyContext):
    if not ctx.robot.has_induced_flow:
        raise SystemExit(f'flap study induced_delay: robot {ctx.robot.name!r} has no induced-flow receiver (no tail)')
    freqs = sweep_frequencies(ctx.params, ctx.params['induced_delay']['freq_step_hz'], ctx.robot.f_hover_hz,
                              ctx.params['trim']['band_above_hz'])
    return [ctx.spec(i, f'{f:g}Hz', f, params={}) for i, f in enumerate(freqs)]


def tail_force(res) -> np.ndarray:
    """Magnitude of the summed force of the induced-flow receivers (tails), (n,) N."""
    tails = [res.surface_force_N[s] for s in res.tails]
    if not tails:
        return np.zeros_like(res.t_s)
    return np.linalg.norm(np.sum(tails, axis=0), axis=1)


def row_for(res) -> dict:
    f = res.spec.freq_hz
    speed = np.linalg.norm(res.induced_mps, axis=1)
    d = res.delay_s[np.isfinite(res.delay_s)]
    delay = float(np.mean(d)) if d.size else float('nan')
    tf = tail_force(res)
    spec = harmonic_spectrum(tf, res.t_s, f, 6)
    return {'freq_hz': f, 'induced_speed_mean_mps': float(np.mean(speed)), 'delay_s': delay,
            'delay_phase_deg': 360.0 * f * delay, 'delay_min_s': float(np.min(d)) if d.size else float('nan'),
            'delay_max_s': float(np.max(d)) if d.size else float('nan'),
            'tail_force_dominant_harmonic': dominant_harmonic(tf, res.t_s, f, 6),
            'tail_force_h1_N': float(spec[0]), 'tail_force_h2_N': float(spec[1])}


def reduce(ctx: StudyContext, results):
    return COLUMNS, [row_for(r) for r in results]


SUMMARY_COLUMNS = ['freq_hz', 'delay_s', 'inv_f2_s2', 'delay_f2_s_hz2', 'delay_fit_s', 'residual_rel']


def inverse_square_table(rows) -> tuple[list[dict], dict]:
    """Rows of the delay against 1/f^2 and the fit {k_s_hz2, r2, exponent, n} (finite delays only)."""
    ok = [r for r in rows if np.isfinite(r['delay_s']) and r['delay_s'] > 0]
    f = np.array([r['freq_hz'] for r in ok], dtype=float)
    d = np.array([r['delay_s'] for r in ok], dtype=float)
    if len(ok) < 2:
        return [], {'k_s_hz2': float('nan'), 'r2': float('nan'), 'exponent': float('nan'), 'n': len(ok)}
    x = 1.0 / f ** 2
    k = float(x @ d / (x @ x))
    fit = k * x
    r2 = 1.0 - float(np.sum((d - fit) ** 2) / np.sum((d - d.mean()) ** 2))
    exponent = -float(np.polyfit(np.log(f), np.log(d), 1)[0])
    table = [{'freq_hz': fi, 'delay_s': di, 'inv_f2_s2': xi, 'delay_f2_s_hz2': di * fi ** 2, 'delay_fit_s': ti,
              'residual_rel': (di - ti) / ti} for fi, di, xi, ti in zip(f, d, x, fit)]
    return table, {'k_s_hz2': k, 'r2': r2, 'exponent': exponent, 'n': len(ok)}


def format_table(table, fit, paper_exponent: float | None = None) -> str:
    lines = ['  f [Hz]  T_d [s]  1/f^2 [s^2]  T_d f^2 [s Hz^2]  k/f^2 [s]  residual']
    lines += [f"  {r['freq_hz']:6.1f}  {r['delay_s']:7.4f}  {r['inv_f2_s2']:11.5f}  {r['delay_f2_s_hz2']:16.2f}  "
              f"{r['delay_fit_s']:9.4f}  {100 * r['residual_rel']:+6.1f} %" for r in table]
    paper = f' (paper: {paper_exponent:g})' if paper_exponent is not None else ''
    lines.append(f"  T_d = k / f^2 with k = {fit['k_s_hz2']:.3f} s Hz^2, R^2 = {fit['r2']:.4f}; "
                 f"power law T_d ~ f^-{fit['exponent']:.2f}{paper}")
    return '\n'.join(lines)


def plot(ctx: StudyContext, rows, path, fit=None):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    f = np.array([r['freq_hz'] for r in rows])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    axes[0].plot(f, [1e3 * r['delay_s'] for r in rows], 'o-')
    axes[0].fill_between(f, [1e3 * r['delay_min_s'] for r in rows], [1e3 * r['delay_max_s'] for r in rows],
                         alpha=0.2, label='min..max over the window')
    if fit and np.isfinite(fit['k_s_hz2']):
        axes[0].plot(f, 1e3 * fit['k_s_hz2'] / f ** 2, 'k--', lw=1,
                     label=f"k / f^2, k = {fit['k_s_hz2']:.2f} s Hz^2 (R^2 {fit['r2']:.3f}); fit f^-{fit['exponent']:.2f}")
    axes[0].set_ylabel('wake delay T_d [ms]')
    axes[0].legend(fontsize=8)
    axes[1].plot(f, [r['delay_phase_deg'] for r in rows], 's-', color='C1')
    axes[1].set_ylabel('delay as cycle phase 360 f T_d [deg]')
    axes[2].plot(f, [r['induced_speed_mean_mps'] for r in rows], '^-', color='C2', label='mean |u_i|')
    axes[2].set_ylabel('cycle-mean induced speed [m/s]')
    ax2 = axes[2].twinx()
    ax2.plot(f, [r['tail_force_h1_N'] for r in rows], 'x--', color='C3', label='tail |F| at f')
    ax2.plot(f, [r['tail_force_h2_N'] for r in rows], 'x-', color='C4', label='tail |F| at 2f')
    ax2.set_ylabel('tail force harmonic amplitude [N]')
    axes[2].legend(loc='upper left', fontsize=8)
    ax2.legend(loc='lower right', fontsize=8)
    for ax in axes:
        ax.set_xlabel('flapping frequency [Hz]')
        ax.grid(alpha=0.3)
        if ctx.robot.f_hover_hz:
            ax.axvline(ctx.robot.f_hover_hz, color='grey', ls=':', lw=1)
    fig.suptitle(f'induced-flow delay to the tails - robot {ctx.robot.name}, strip velocity {ctx.strip_velocity}',
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
