"""induced_delay: the wing-tail wake delay and its phase against the flapping frequency (1 Hz steps).

Per frequency (zero bias, body fixed): the cycle-mean induced speed |u_i| at the wings' actuator disk
(m/s), the delay T_d = distance / mean |u_i| with which the tails see it (s, docs/model.md section 3), and
that delay as a phase of the flapping cycle, 360 f T_d (deg). Also the tails' force fundamental:
which harmonic of the stroke frequency dominates the tail force (docs/model.md expects 2).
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


def plot(ctx: StudyContext, rows, path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    f = np.array([r['freq_hz'] for r in rows])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    axes[0].plot(f, [1e3 * r['delay_s'] for r in rows], 'o-')
    axes[0].fill_between(f, [1e3 * r['delay_min_s'] for r in rows], [1e3 * r['delay_max_s'] for r in rows],
                         alpha=0.2, label='min..max over the window')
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
