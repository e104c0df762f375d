"""Every plot has the right axes, labels and lines (checked on the matplotlib objects)."""
from __future__ import annotations

import numpy as np
import pytest

import synthetic as S
from flap_tools.analysis.report import build_figures
from flap_tools.analysis.runlog import load_run
from flap_tools.analysis.summary import summarize


@pytest.fixture(scope='module')
def figs(synthetic_bag):
    run = load_run(synthetic_bag)
    return build_figures(run, summarize(run))


def labels(ax):
    return [line.get_label() for line in ax.get_lines()]


def test_all_six_plots_are_made(figs):
    assert set(figs) == {'attitude', 'path', 'commands', 'wrench', 'stroke_forces', 'span_distribution'}
    for name, fig in figs.items():
        assert not isinstance(fig, str), f'{name}: {fig}'


def test_attitude_plot(figs):
    axes = figs['attitude'].axes
    assert len(axes) == 4
    assert [a.get_ylabel() for a in axes] == ['roll (deg)', 'pitch (deg)', 'yaw (deg)', 'Psi (-)']
    assert axes[-1].get_xlabel() == 'time (s)'
    assert 'ZYX Euler angles and Psi' in axes[0].get_title()
    assert labels(axes[2]) == ['yaw', 'yaw desired']
    assert labels(axes[3]) == ['Psi(R, R_d)']
    # the yaw line carries the synthetic Rz angle (deg)
    y = axes[2].get_lines()[0].get_ydata()
    assert np.nanmax(y) == pytest.approx(np.degrees(S.THETA_TRANSIENT), rel=1e-6)
    assert y[-1] == pytest.approx(np.degrees(S.THETA_SS), rel=1e-6)


def test_path_plot(figs):
    ax3, ax2 = figs['path'].axes
    assert (ax3.get_xlabel(), ax3.get_ylabel(), ax3.get_zlabel()) == ('x (m)', 'y (m)', 'z (m)')
    assert ax3.get_title().endswith('3D path') and ax2.get_title().endswith('top view')
    assert (ax2.get_xlabel(), ax2.get_ylabel()) == ('x (m)', 'y (m)')
    assert labels(ax2) == ['actual', 'desired', 'actual (window)']
    assert labels(ax3) == ['actual', 'desired']


def test_commands_plot(figs):
    axes = figs['commands'].axes
    assert [a.get_ylabel() for a in axes] == ['wing_bias_left (rad)', 'wing_bias_right (rad)', 'rudder (rad)',
                                              'flap_frequency (Hz)']
    # one command step line + two limit lines per axis
    assert all(len(a.get_lines()) == 3 for a in axes)
    assert axes[-1].get_xlabel() == 'time (s)'


def test_wrench_plot(figs):
    f, t = figs['wrench'].axes
    assert (f.get_ylabel(), t.get_ylabel()) == ('force (N)', 'torque (N m)')
    assert labels(f) == ['force x', 'force y', 'force z']


def test_stroke_forces_plot(figs):
    axes = figs['stroke_forces'].axes
    assert [a.get_title() for a in axes] == ['translational lift', 'translational drag', 'rotational', 'added mass']
    for a in axes:
        assert labels(a) == ['x', 'y', 'z', '|F|']
        assert a.get_ylabel() == 'force (N)'
    assert axes[2].get_xlabel() == 'stroke phase (cycles)'
    x = axes[0].get_lines()[0].get_xdata()
    assert 0.0 <= x.min() < 0.1 and 0.9 < x.max() <= 1.0      # one whole cycle
    # lift z summed over 2 x 8 strips: 0.01 r (1 + sin) summed: peak at phase 0.25
    lz = axes[0].get_lines()[2].get_ydata()
    r_sum = 2 * sum(0.01 + 0.015 * i for i in range(S.N_STRIPS))
    assert lz.max() == pytest.approx(0.02 * r_sum, rel=0.02)


def test_span_distribution_plot(figs):
    axes = figs['span_distribution'].axes
    assert len(axes) == 3
    for a in axes:
        assert a.get_xlabel() == 'span position from the root strip (m)'
        assert a.get_title().startswith('t = ')
        assert labels(a) == ['surface 0', 'surface 1']
        assert len(a.get_lines()[0].get_xdata()) == S.N_STRIPS
    assert axes[0].get_ylabel() == 'strip force |F| (N)'


def test_real_flight_plots_say_why_aero_plots_are_missing(imported_tau3):
    run = load_run(imported_tau3)
    figs = build_figures(run, summarize(run))
    assert not isinstance(figs['attitude'], str) and not isinstance(figs['commands'], str)
    assert 'no /flap/aero/elements' in figs['stroke_forces']
    assert 'no /flap/aero/wrench' in figs['wrench']
