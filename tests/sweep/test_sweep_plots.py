"""Sweep figures and summary: right axes, labels, data, and the best/worst settings named."""
from __future__ import annotations

import copy
import math

import numpy as np

import sweep_toyfn
from flap_tools.sweep.plots import grid_means, heatmap, make_plots, metric_vs_param, summary_markdown
from flap_tools.sweep.spec import spec_from_dict

BASE = {'robot': 'xwing', 'duration_s': 1.0, 'toy': {'x': 0.0, 'y': 0.0}}


def grid_spec(draws=2):
    return spec_from_dict({'seed': 1, 'base': {'scenario': 'inline'}, 'draws': draws,
                           'parameters': {'toy.x': {'values': [1.0, 2.0, 3.0]}, 'toy.y': {'values': [0.0, 0.2]}},
                           'metrics': ['psi_max', 'psi_rms']}, '<t>', base_scenario=copy.deepcopy(BASE))


def rows_of(spec, fail=()):
    rows = [sweep_toyfn.toy_run(r) for r in spec.runs()]
    for r in rows:
        if r['index'] in fail:
            r.update(status='failed', reason='ValueError: test', psi_max=math.nan, psi_rms=math.nan)
    return rows


def test_metric_vs_discrete_param_axes_and_data():
    s = grid_spec()
    rows = rows_of(s, fail={0})
    fig = metric_vs_param(rows, s, 'psi_max', s.parameters[0])
    ax = fig.axes[0]
    assert ax.get_xlabel() == 'toy.x' and ax.get_ylabel() == 'psi_max [1]'
    assert '11 ok, 1 not ok' in ax.get_title()
    run_pts, fail_pts = ax.collections[0].get_offsets(), ax.collections[-1].get_offsets()
    assert len(run_pts) == 11 and len(fail_pts) == 1 and fail_pts[0][0] == 1.0
    # The mean line goes through the per-value means of the ok runs.
    mean_line = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 3][0]
    for xv, yv in zip(mean_line.get_xdata(), mean_line.get_ydata()):
        vals = [r['psi_max'] for r in rows if r['toy.x'] == xv and r['status'] == 'ok']
        assert yv == np.mean(vals)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ['run', 'not ok (1)', 'mean +- std'] or set(labels) == {'run', 'not ok (1)', 'mean +- std'}


def test_metric_vs_random_param_has_binned_spread():
    s = spec_from_dict({'seed': 2, 'base': {'scenario': 'inline'}, 'draws': 60,
                        'parameters': {'toy.x': {'distribution': 'uniform', 'low': 0.0, 'high': 4.0}},
                        'metrics': ['psi_max']}, '<t>', base_scenario=copy.deepcopy(BASE))
    rows = rows_of(s)
    ax = metric_vs_param(rows, s, 'psi_max', s.parameters[0]).axes[0]
    assert ax.get_xlabel() == 'toy.x'
    assert len(ax.collections[0].get_offsets()) == 60
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith('binned mean +- std (7 bins)') for t in legend), legend
    binned = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 7][0]
    # (x - 2)^2 has its minimum in the middle bins.
    assert np.argmin(binned.get_ydata()) in (3,)


def test_categorical_parameter_gets_named_ticks():
    s = spec_from_dict({'seed': 2, 'base': {'scenario': 'inline'}, 'draws': 2,
                        'parameters': {'attitude_controller': {'values': ['tau1', 'tau2', 'tau3']}},
                        'metrics': ['psi_max']}, '<t>', base_scenario=copy.deepcopy(BASE))
    ax = metric_vs_param(rows_of(s), s, 'psi_max', s.parameters[0]).axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ['tau1', 'tau2', 'tau3']


def test_heatmap_of_a_two_axis_grid(tmp_path):
    s = grid_spec()
    rows = rows_of(s, fail={6, 7})  # both draws of (x=2, y=0.2): no ok run in that cell
    fig = heatmap(rows, s, 'psi_max')
    ax = fig.axes[0]
    assert ax.get_xlabel() == 'toy.y' and ax.get_ylabel() == 'toy.x'
    assert [t.get_text() for t in ax.get_xticklabels()] == ['0', '0.2']
    assert [t.get_text() for t in ax.get_yticklabels()] == ['1', '2', '3']
    img = ax.images[0].get_array()
    assert img.shape == (3, 2) and img.mask[1, 1] and not img.mask[1, 0]
    _, _, mean, n = grid_means(rows, s, 'psi_max')
    assert n[1, 1] == 0 and n[0, 0] == 2
    assert np.allclose(img[0, 0], np.mean([r['psi_max'] for r in rows[:2]]))
    assert fig.axes[1].get_ylabel() == 'mean psi_max [1] over 2 draws'
    # The best cell (min psi_max among ok cells) is (x=2, y=0): outlined.
    box = ax.patches[0]
    assert box.get_xy() == (-0.5, 0.5)
    paths = make_plots(rows, s, tmp_path)
    names = sorted(p.name for p in paths)
    assert names == sorted(['psi_max_vs_toy.x.png', 'psi_max_vs_toy.y.png', 'heatmap_psi_max.png',
                            'psi_rms_vs_toy.x.png', 'psi_rms_vs_toy.y.png', 'heatmap_psi_rms.png',
                            'ok_fraction_vs_toy.x.png', 'ok_fraction_vs_toy.y.png'])  # some runs not ok
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_no_heatmap_without_two_axes():
    s = spec_from_dict({'seed': 2, 'base': {'scenario': 'inline'},
                        'parameters': {'toy.x': {'values': [1.0, 2.0]}}, 'metrics': ['psi_max']},
                       '<t>', base_scenario=copy.deepcopy(BASE))
    assert heatmap(rows_of(s), s, 'psi_max') is None


def test_summary_names_best_and_worst_settings():
    s = grid_spec()
    rows = rows_of(s, fail={11})
    text = summary_markdown(rows, s)
    assert 'ok 11' in text and 'failed 1' in text and '1 x failed: ValueError: test' in text
    assert '- best setting: toy.x=2, toy.y=0.2' in text
    assert '- worst setting: toy.x=1, toy.y=0' in text or '- worst setting: toy.x=3, toy.y=0' in text
    best = min((r for r in rows if r['status'] == 'ok'), key=lambda r: r['psi_max'])
    assert f'- best run: #{best["index"]} (seed {best["seed"]})' in text


def test_ok_fraction_plot_and_robustness_lines():
    from flap_tools.sweep.plots import ok_fraction_vs_param

    s = grid_spec(draws=2)
    rows = rows_of(s, fail={0, 1, 2})  # x=1: 1 of 4 ok; x=2, x=3: all ok
    for r in rows:
        r['sim_time_s'] = 0.5 if r['index'] in (0, 1, 2) else 1.0
    ax = ok_fraction_vs_param(rows, s, s.parameters[0]).axes[0]
    line = ax.get_lines()[0]
    assert list(line.get_xdata()) == [1.0, 2.0, 3.0] and list(line.get_ydata()) == [0.25, 1.0, 1.0]
    assert ax.get_ylabel() == 'fraction of runs ok' and ax.get_xlabel() == 'toy.x'
    assert len(ax.figure.axes[1].collections[0].get_offsets()) == 12
    text = summary_markdown(rows, s)
    assert '- longest run not ok: #2' in text and '- shortest run not ok: #0' in text
