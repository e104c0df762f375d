"""Figures and the summary of a sweep.

- `metric_vs_param`: one metric against one swept parameter. Discrete values: every run as a dot
  (jittered sideways) plus mean +- std per value. Random draws: every run as a dot plus the mean +- std
  in equal-width bins. Runs that did not finish well are marked as red crosses along the bottom.
- `heatmap`: for a two-axis grid, the mean of a metric over the draws of each grid cell (grey: no ok
  run in that cell), the best cell outlined.
- `summary_markdown`: counts, failure reasons, metric statistics, best and worst settings.
"""
from __future__ import annotations

import math
import re
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from flap_tools.sweep.results import STATUS_OK
from flap_tools.sweep.spec import Parameter, SweepSpec

# Units of analyze_bag's metrics (docs/model.md section 5: Psi is dimensionless, |e_p| in metres).
METRIC_UNITS = {'psi_max': '1', 'psi_rms': '1', 'pos_err_max': 'm', 'pos_err_rms': 'm', 'window_s': 's'}


def _label(metric: str) -> str:
    unit = METRIC_UNITS.get(metric)
    return f'{metric} [{unit}]' if unit else metric


def _ok(rows, metric):
    return [r for r in rows if r.get('status') == STATUS_OK and _finite(r.get(metric))]


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _better(goal: str):
    return (lambda a, b: a < b) if goal == 'min' else (lambda a, b: a > b)


def _positions(param: Parameter, rows):
    """x positions of rows and (ticks, labels) for categorical parameters."""
    if param.numeric:
        return [float(r[param.path]) for r in rows], None
    cats = list(param.values) if param.values else sorted({str(r[param.path]) for r in rows})
    cats = [str(c) for c in cats]
    where = {c: i for i, c in enumerate(cats)}
    return [float(where.get(str(r[param.path]), -1)) for r in rows], (list(range(len(cats))), cats)


def metric_vs_param(rows: list[dict], spec: SweepSpec, metric: str, param: Parameter):
    """Figure of metric against param (see module docstring); returns the matplotlib Figure."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), layout='constrained')
    ax = fig.add_subplot()
    ok = _ok(rows, metric)
    bad = [r for r in rows if r not in ok]
    x, cats = _positions(param, ok)
    y = [float(r[metric]) for r in ok]
    xb, _ = _positions(param, bad)
    discrete = param.kind == 'values' or param.dist == 'choice'
    rng = np.random.default_rng(0)  # jitter only: fixed so that figures are reproducible
    if discrete:
        levels = sorted(set(x))
        step = min(np.diff(levels)) if len(levels) > 1 else 1.0
        jit = rng.uniform(-0.08, 0.08, len(x)) * step if len(x) else np.array([])
        ax.scatter(np.asarray(x) + jit, y, s=12, alpha=0.45, color='C0', label='run', zorder=2)
        means = [np.mean([yy for xx, yy in zip(x, y) if xx == lv]) for lv in levels]
        stds = [np.std([yy for xx, yy in zip(x, y) if xx == lv]) for lv in levels]
        ax.errorbar(levels, means, yerr=stds, color='C1', marker='o', capsize=4, lw=1.5,
                    label='mean +- std', zorder=3)
    else:
        ax.scatter(x, y, s=12, alpha=0.45, color='C0', label='run', zorder=2)
        if len(x) >= 6:
            nb = int(min(10, max(3, len(x) // 8)))
            edges = np.linspace(min(x), max(x), nb + 1)
            idx = np.clip(np.digitize(x, edges) - 1, 0, nb - 1)
            centres, means, stds = [], [], []
            for b in range(nb):
                sel = [yy for yy, k in zip(y, idx) if k == b]
                if sel:
                    centres.append(0.5 * (edges[b] + edges[b + 1]))
                    means.append(np.mean(sel))
                    stds.append(np.std(sel))
            ax.errorbar(centres, means, yerr=stds, color='C1', marker='o', capsize=4, lw=1.5,
                        label=f'binned mean +- std ({nb} bins)', zorder=3)
    if bad:
        ax.scatter(xb, [0.02] * len(xb), marker='x', color='red', s=30, transform=ax.get_xaxis_transform(),
                   label=f'not ok ({len(bad)})', zorder=4, clip_on=False)
    allx = [v for v in list(x) + list(xb) if math.isfinite(v)]
    if allx:  # the crosses are drawn in axes coordinates: make the x range cover them too
        lo, hi = min(allx), max(allx)
        pad = 0.05 * (hi - lo) if hi > lo else 0.5
        ax.set_xlim(lo - pad, hi + pad)
    if cats is not None:
        ax.set_xticks(cats[0], cats[1])
    ax.set_xlabel(param.path)
    ax.set_ylabel(_label(metric))
    ax.set_title(f'{spec.name}: {metric} vs {param.path} ({len(ok)} ok, {len(bad)} not ok)', fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc='best')
    return fig


def ok_fraction_vs_param(rows: list[dict], spec: SweepSpec, param: Parameter):
    """Robustness view: fraction of runs that finished ok (per value, or in equal-width bins for random
    draws; left axis) and the simulated time each run reached (dots; right axis), against param."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), layout='constrained')
    ax = fig.add_subplot()
    x, cats = _positions(param, rows)
    ok = [1.0 if r.get('status') == STATUS_OK else 0.0 for r in rows]
    discrete = param.kind == 'values' or param.dist == 'choice'
    if discrete:
        centres = sorted(set(x))
        frac = [np.mean([o for xx, o in zip(x, ok) if xx == c]) for c in centres]
        counts = [sum(1 for xx in x if xx == c) for c in centres]
    else:
        nb = int(min(10, max(1, len(x) // 8)))
        edges = np.linspace(min(x), max(x), nb + 1) if x else np.array([0.0, 1.0])
        idx = np.clip(np.digitize(x, edges) - 1, 0, nb - 1)
        centres, frac, counts = [], [], []
        for b in range(nb):
            sel = [o for o, k in zip(ok, idx) if k == b]
            if sel:
                centres.append(0.5 * (edges[b] + edges[b + 1]))
                frac.append(float(np.mean(sel)))
                counts.append(len(sel))
    ax.plot(centres, frac, 'o-', color='C2', label='fraction ok')
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel('fraction of runs ok')
    ax.set_xlabel(param.path)
    ax2 = ax.twinx()
    t = [float(r['sim_time_s']) if _finite(r.get('sim_time_s')) else math.nan for r in rows]
    ax2.scatter(x, t, s=10, alpha=0.4, color='C0', label='sim time reached')
    ax2.set_ylabel('sim time reached [s]')
    if cats is not None:
        ax.set_xticks(cats[0], cats[1])
    n_ok = int(sum(ok))
    ax.set_title(f'{spec.name}: runs ok vs {param.path} ({n_ok}/{len(rows)} ok; {sum(counts)} runs in '
                 f'{len(centres)} {"values" if discrete else "bins"})', fontsize=10)
    ax.grid(True, alpha=0.3)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc='best')
    return fig


def grid_means(rows: list[dict], spec: SweepSpec, metric: str):
    """(axis0 values, axis1 values, mean matrix [len0 x len1] with NaN for cells without ok runs, counts)."""
    a0, a1 = spec.axes[0], spec.axes[1]
    v0, v1 = [str(v) for v in a0.values], [str(v) for v in a1.values]
    acc = defaultdict(list)
    for r in _ok(rows, metric):
        acc[(str(r[a0.path]) if not a0.numeric else str(_as_value(a0, r[a0.path])),
             str(r[a1.path]) if not a1.numeric else str(_as_value(a1, r[a1.path])))].append(float(r[metric]))
    mean = np.full((len(v0), len(v1)), np.nan)
    n = np.zeros((len(v0), len(v1)), dtype=int)
    for i, a in enumerate(v0):
        for j, b in enumerate(v1):
            vals = acc.get((a, b), [])
            if vals:
                mean[i, j], n[i, j] = np.mean(vals), len(vals)
    return a0.values, a1.values, mean, n


def _as_value(param: Parameter, x):
    """The axis value a (float) results cell stands for (Parquet stores numeric axes as float)."""
    for v in param.values:
        if math.isclose(float(v), float(x), rel_tol=1e-12, abs_tol=1e-15):
            return v
    return x


def heatmap(rows: list[dict], spec: SweepSpec, metric: str):
    """Heat map of a two-axis grid (None unless the spec is a grid over exactly two value axes)."""
    if spec.design != 'grid' or len(spec.axes) != 2:
        return None
    from matplotlib.figure import Figure

    v0, v1, mean, n = grid_means(rows, spec, metric)
    fig = Figure(figsize=(6.4, 5.0), layout='constrained')
    ax = fig.add_subplot()
    masked = np.ma.masked_invalid(mean)
    import matplotlib

    cmap = matplotlib.colormaps['viridis'].with_extremes(bad='lightgrey')
    im = ax.imshow(masked, origin='lower', aspect='auto', cmap=cmap)
    ax.set_xticks(range(len(v1)), [f'{v:g}' if isinstance(v, float) else str(v) for v in v1])
    ax.set_yticks(range(len(v0)), [f'{v:g}' if isinstance(v, float) else str(v) for v in v0])
    ax.set_xlabel(spec.axes[1].path)
    ax.set_ylabel(spec.axes[0].path)
    cb = fig.colorbar(im, ax=ax)
    cb.set_label(f'mean {_label(metric)}' + (f' over {spec.draws} draws' if spec.draws > 1 else ''))
    for i in range(mean.shape[0]):
        for j in range(mean.shape[1]):
            txt = f'{mean[i, j]:.3g}' if n[i, j] else 'failed'
            ax.text(j, i, txt, ha='center', va='center', fontsize=7, color='w' if n[i, j] else 'k')
    if np.isfinite(mean).any():
        flat = np.nanargmin(mean) if spec.objective_goal == 'min' else np.nanargmax(mean)
        bi, bj = np.unravel_index(flat, mean.shape)
        from matplotlib.patches import Rectangle

        ax.add_patch(Rectangle((bj - 0.5, bi - 0.5), 1, 1, fill=False, ec='red', lw=2))
    ax.set_title(f'{spec.name}: {metric} ({spec.objective_goal} is best, red box)', fontsize=10)
    return fig


def _safe(name: str) -> str:
    """A file-name-safe form of a parameter or metric path (start.position[2] -> start.position_2)."""
    return re.sub(r'_+$', '', re.sub(r'[^A-Za-z0-9_.-]+', '_', name))


def make_plots(rows: list[dict], spec: SweepSpec, out_dir: str | Path) -> list[Path]:
    """Write every figure as DIR/plots/*.png; returns their paths."""
    out = Path(out_dir) / 'plots'
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for metric in spec.metrics:
        for p in spec.parameters:
            fig = metric_vs_param(rows, spec, metric, p)
            path = out / f'{_safe(metric)}_vs_{_safe(p.path)}.png'
            fig.savefig(path, dpi=110)
            paths.append(path)
        fig = heatmap(rows, spec, metric)
        if fig is not None:
            path = out / f'heatmap_{_safe(metric)}.png'
            fig.savefig(path, dpi=110)
            paths.append(path)
    if rows and any(r.get('status') != STATUS_OK for r in rows):
        for p in spec.parameters:
            fig = ok_fraction_vs_param(rows, spec, p)
            path = out / f'ok_fraction_vs_{_safe(p.path)}.png'
            fig.savefig(path, dpi=110)
            paths.append(path)
    return paths


def _fmt(v) -> str:
    if isinstance(v, float):
        return f'{v:.4g}'
    return str(v)


def _params_txt(spec: SweepSpec, r: dict) -> str:
    return ', '.join(f'{p.path}={_fmt(r.get(p.path))}' for p in spec.parameters)


def best_worst(rows: list[dict], spec: SweepSpec):
    """(best row, worst row) among ok runs by the objective metric; (None, None) without ok runs."""
    m = spec.objective_metric
    ok = _ok(rows, m)
    if not ok:
        return None, None
    ok.sort(key=lambda r: (r[m], r['index']))
    return (ok[0], ok[-1]) if spec.objective_goal == 'min' else (ok[-1], ok[0])


def point_stats(rows: list[dict], spec: SweepSpec):
    """Per design point: (axis values dict, mean, std, n ok, n runs) of the objective metric."""
    m = spec.objective_metric
    groups = defaultdict(list)
    for r in rows:
        groups[r['index'] // spec.draws].append(r)
    out = []
    for k in sorted(groups):
        g = groups[k]
        vals = [float(r[m]) for r in _ok(g, m)]
        out.append((spec.point(k), float(np.mean(vals)) if vals else math.nan,
                    float(np.std(vals)) if vals else math.nan, len(vals), len(g)))
    return out


def summary_markdown(rows: list[dict], spec: SweepSpec, plots: list[Path] | None = None,
                     out_dir: str | Path | None = None) -> str:
    """A short Markdown summary naming the best and worst settings."""
    status = Counter(r.get('status') for r in rows)
    lines = [f'# Sweep `{spec.name}`', '',
             f'- spec: `{spec.source}`; base scenario: `{spec.scenario_name}`; seed {spec.seed}; ' +
             (f'design {spec.design}, {spec.n_points} point(s) x {spec.draws} draw(s) = {spec.n_runs} runs'
              if spec.axes else f'random design: {spec.draws} draws'),
             f'- recorded: {len(rows)} runs: ' + ', '.join(f'{k} {v}' for k, v in sorted(status.items())),
             f'- swept: ' + ', '.join(
                 f'`{p.path}` ({"values " + str(list(p.values)) if p.kind == "values" else p.dist + " " + str(dict(p.args) or list(p.values))})'
                 for p in spec.parameters)]
    win = [(r['window_start_s'], r['window_end_s']) for r in rows
           if r.get('status') == STATUS_OK and _finite(r.get('window_start_s')) and _finite(r.get('window_end_s'))]
    if win:
        ws = sorted({(round(a, 3), round(b, 3)) for a, b in win})
        txt = f'[{ws[0][0]:g}, {ws[0][1]:g}] s' if len(ws) == 1 else \
            f'from [{ws[0][0]:g}, {ws[0][1]:g}] s to [{ws[-1][0]:g}, {ws[-1][1]:g}] s ({len(ws)} distinct)'
        lines.append(f'- metrics over the steady-state window of analyze_bag: {txt} '
                     f'(per run: window_start_s, window_end_s)')
    groups: dict = defaultdict(list)
    for r in rows:
        if r.get('status') != STATUS_OK:
            # Early ends group by the simulator's end reason (their details differ in time and height).
            key = f'{r["status"]}: ended early: {r["end_reason"]}' if r.get('status') == 'diverged' and \
                r.get('end_reason') else f'{r.get("status")}: {r.get("reason") or "(no reason)"}'
            groups[key].append(r)
    if groups:
        lines += ['', f'## Runs not ok: {sum(map(len, groups.values()))} of {len(rows)}', '']
        for key, rs in sorted(groups.items(), key=lambda kv: -len(kv[1]))[:6]:
            ex = f' (e.g. #{rs[0]["index"]}: {rs[0]["reason"]})' if rs[0].get('reason') and rs[0]['reason'] not in key else ''
            lines.append(f'- {len(rs)} x {key}{ex}')
    lines += ['', '## Metrics over ok runs', '', '| metric | n | mean | std | min | median | p95 | max |',
              '|---|---|---|---|---|---|---|---|']
    for m in spec.metrics:
        v = np.array([float(r[m]) for r in _ok(rows, m)])
        if v.size:
            lines.append(f'| {m} | {v.size} | {v.mean():.4g} | {v.std():.4g} | {v.min():.4g} | '
                         f'{np.median(v):.4g} | {np.percentile(v, 95):.4g} | {v.max():.4g} |')
        else:
            lines.append(f'| {m} | 0 | - | - | - | - | - | - |')
    m, goal = spec.objective_metric, spec.objective_goal
    lines += ['', f'## Best and worst (objective: {m}, {goal} is best)', '']
    if spec.axes and spec.n_points > 1:
        ps = [p for p in point_stats(rows, spec) if p[3] > 0]
        if ps:
            ps.sort(key=lambda p: p[1], reverse=(goal == 'max'))
            for tag, p in (('best setting', ps[0]), ('worst setting', ps[-1])):
                axes = ', '.join(f'{k}={_fmt(v)}' for k, v in p[0].items())
                lines.append(f'- {tag}: {axes}: mean {m} {p[1]:.4g} +- {p[2]:.4g} ({p[3]}/{p[4]} runs ok)')
    best, worst = best_worst(rows, spec)
    not_ok = [r for r in rows if r.get('status') != STATUS_OK and _finite(r.get('sim_time_s'))]
    if not_ok:
        # Robustness: among runs that did not finish, which lasted longest and shortest.
        not_ok.sort(key=lambda r: (r['sim_time_s'], r['index']))
        for tag, r in (('longest run not ok', not_ok[-1]), ('shortest run not ok', not_ok[0])):
            lines.append(f'- {tag}: #{r["index"]}: {_params_txt(spec, r)} -> ended at t = '
                         f'{r["sim_time_s"]:.3g} s ({r["reason"]})')
    if best is None:
        lines.append('- no run finished ok: no best or worst setting by the objective')
    else:
        for tag, r in (('best run', best), ('worst run', worst)):
            mets = ', '.join(f'{k}={_fmt(r[k])}' for k in spec.metrics)
            lines.append(f'- {tag}: #{r["index"]} (seed {r["seed"]}): {_params_txt(spec, r)} -> {mets}')
    if plots:
        base = Path(out_dir) if out_dir else None
        lines += ['', '## Plots', '']
        lines += [f'- `{p.relative_to(base) if base else p}`' for p in plots]
    return '\n'.join(lines) + '\n'
