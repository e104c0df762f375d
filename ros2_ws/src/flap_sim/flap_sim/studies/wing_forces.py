"""wing_forces: each wing's translational, rotational and added-mass force over the cycle.

The paper's cases: 10 Hz, 15 Hz and 15 Hz in a 3 m/s side wind (config/studies.yaml
`wing_forces.cases`), body fixed, zero bias. Per case, over the last `cycles_shown` cycles (CSV):
each wing's force split by blade-element term (docs/model.md section 2; translational = lift +
drag), as magnitude |F| and as its body-Z (thrust) part, the wing's pitch deviation and whether its
hinge sits at a stopper. NAME_summary.csv, per case and wing: each term's peak |F| and cycle mean of
its body-Z part, the fraction of the period at the stopper, and the paper's figures beside them
(its ~0.08 N added-mass peak at 10 Hz, "more than 25 % of the period at the stopper").
"""
from __future__ import annotations

import numpy as np

from .context import StudyContext
from .harness import COMPONENTS
from .passive_rotation import case_label, stopper_fraction, wind_columns

TERMS = tuple(COMPONENTS)   # translational, rotational, added_mass


def build(ctx: StudyContext):
    p = ctx.params['wing_forces']
    if not ctx.robot.wings:
        raise SystemExit(f'flap study wing_forces: robot {ctx.robot.name!r} has no wings')
    specs = []
    for i, c in enumerate(p['cases']):
        label = case_label(c['freq_hz'], c['wind_mps'])
        specs.append(ctx.spec(i, label, c['freq_hz'], wind_world_mps=tuple(float(x) for x in c['wind_mps']),
                              components=True, average_cycles=max(p['cycles_shown'], ctx.params['average_cycles']),
                              params={'case': label, **wind_columns(c['wind_mps']),
                                      'paper_added_mass_peak_N': c.get('paper_added_mass_peak')}))
    return specs


def columns(results) -> list:
    wings = _wings(results[0])
    cols = ['case', 'freq_hz', 'wind_x_mps', 'wind_y_mps', 'wind_z_mps', 't_s', 'cycle']
    for w in wings:
        cols += [f'{w}_{t}_N' for t in TERMS] + [f'{w}_{t}_z_N' for t in TERMS]
        h = results[0].surface_hinge.get(w)
        if h:
            cols += [f'{w}_pitch_rad', f'{w}_at_stop']
    return cols


def _wings(res) -> list:
    return [w for w in res.surface_components_N if w in res.surface_hinge]


def summarize(ctx: StudyContext, res) -> list[dict]:
    """One row per wing: each term's peak |F| and mean body-Z force, the stopper fraction, the paper's figures."""
    rows = []
    for w in _wings(res):
        comp = res.surface_components_N[w]
        row = {'case': res.spec.label, 'freq_hz': res.spec.freq_hz, **wind_columns(res.spec.wind_world_mps), 'wing': w}
        for t in TERMS:
            row[f'{t}_peak_N'] = float(np.max(np.linalg.norm(comp[t], axis=1)))
            row[f'{t}_mean_z_N'] = float(np.mean(comp[t][:, 2]))
        h = res.surface_hinge[w]
        row['stopper_fraction'] = stopper_fraction(res, h)
        row['paper_added_mass_peak_N'] = res.spec.params.get('paper_added_mass_peak_N')
        row['paper_stopper_fraction_min'] = ctx.params['wing_forces']['paper_stopper_fraction_min']
        rows.append(row)
    return rows


SUMMARY_COLUMNS = (['case', 'freq_hz', 'wind_x_mps', 'wind_y_mps', 'wind_z_mps', 'wing']
                   + [f'{t}_peak_N' for t in TERMS] + [f'{t}_mean_z_N' for t in TERMS]
                   + ['stopper_fraction', 'paper_added_mass_peak_N', 'paper_stopper_fraction_min'])


def reduce(ctx: StudyContext, results):
    n_shown = ctx.params['wing_forces']['cycles_shown']
    rows, summary = [], []
    for res in results:
        f = res.spec.freq_hz
        t = res.t_s
        keep = np.flatnonzero(t > t[-1] - n_shown / f - 1e-9)
        t0 = t[keep[0]]
        for k in keep:
            row = {'case': res.spec.label, 'freq_hz': f, **wind_columns(res.spec.wind_world_mps),
                   't_s': t[k] - t0, 'cycle': (t[k] - t0) * f}
            for w in _wings(res):
                comp = res.surface_components_N[w]
                for term in TERMS:
                    row[f'{w}_{term}_N'] = float(np.linalg.norm(comp[term][k]))
                    row[f'{w}_{term}_z_N'] = float(comp[term][k, 2])
                h = res.surface_hinge[w]
                row[f'{w}_pitch_rad'] = float(res.pitch_dev_rad[h][k])
                row[f'{w}_at_stop'] = int(res.at_stop[h][k])
            rows.append(row)
        summary += summarize(ctx, res)
    return columns(results), rows, summary


def plot(ctx: StudyContext, results, summary, path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    n_shown = ctx.params['wing_forces']['cycles_shown']
    fig, axes = plt.subplots(len(results), len(TERMS), figsize=(15, 3.0 * len(results)), squeeze=False, sharex=True)
    for row_ax, res in zip(axes, results):
        f = res.spec.freq_hz
        t = res.t_s
        keep = t > t[-1] - n_shown / f - 1e-9
        cyc = (t[keep] - t[keep][0]) * f
        srows = {r['wing']: r for r in summary if r['case'] == res.spec.label}
        for ax, term in zip(row_ax, TERMS):
            for w in _wings(res):
                mag = np.linalg.norm(res.surface_components_N[w][term][keep], axis=1)
                ax.plot(cyc, mag, lw=1.0, label=f"{w} ({100 * srows[w]['stopper_fraction']:.0f} % at stop)")
            paper = res.spec.params.get('paper_added_mass_peak_N')
            if term == 'added_mass' and paper is not None:
                ax.axhline(paper, color='k', ls=':', lw=1.0, label=f'paper peak {paper:g} N')
            ax.set_title(f'{res.spec.label}: {term.replace("_", " ")} |F|', fontsize=9)
            ax.grid(alpha=0.3)
            ax.set_ylabel('force [N]')
        row_ax[-1].legend(fontsize=7, loc='center left', bbox_to_anchor=(1.005, 0.5))
    for ax in axes[-1]:
        ax.set_xlabel('flapping cycles')
    fig.suptitle(f'per-wing force by blade-element term - robot {ctx.robot.name}, strip velocity {ctx.strip_velocity}',
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
