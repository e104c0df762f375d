"""Metrics on arrays and on a synthetic bag with known errors."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import synthetic as S
from flap_tools.analysis import metrics as M
from flap_tools.analysis.settings import SteadyState


def brute_upsilon(f, l):
    fb = f.mean()
    best = 0.0
    for i in range(len(f)):
        for j in range(i, len(f)):
            best = max(best, abs(float(np.sum(f[i:j + 1] - fb)) * l))
    return math.sqrt(best)


def test_upsilon_matches_brute_force_on_random_signals():
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 50):
        f = rng.normal(size=n)
        assert M.upsilon(f, step_s=0.01) == pytest.approx(brute_upsilon(f, 0.01), rel=1e-12, abs=1e-12)


def test_upsilon_of_a_sine_and_its_units():
    # integral of A sin over a half period = A / (pi f): upsilon = sqrt(A / (pi f))
    A, f = 0.3, 12.0
    t = np.arange(0, 2.0, 1e-4)
    u = M.upsilon(A * np.sin(2 * np.pi * f * t) + 5.0, step_s=1e-4)
    assert u == pytest.approx(math.sqrt(A / (math.pi * f)), rel=1e-3)
    assert M.upsilon(np.full(100, 2.0), step_s=1e-3) == 0.0
    # per-sample steps: same answer on a uniform grid
    assert M.upsilon(A * np.sin(2 * np.pi * f * t), t_s=t) == pytest.approx(u, rel=1e-3)
    with pytest.raises(ValueError):
        M.upsilon([1.0, 2.0])


def test_psi_max_rms_on_known_rotations():
    ang = np.array([0.0, 0.5, 1.0, math.pi])
    R = np.array([S.rz(a) for a in ang])
    I = np.broadcast_to(np.eye(3), R.shape)
    ps = M.psi(R, I)
    assert ps == pytest.approx(1 - np.cos(ang))
    out = M.attitude_metrics(np.arange(4.0), R, I, window=[0.5, 2.5])
    assert out['psi_max'] == pytest.approx(1 - math.cos(1.0))
    assert out['psi_rms'] == pytest.approx(math.sqrt(((1 - math.cos(0.5)) ** 2 + (1 - math.cos(1.0)) ** 2) / 2))
    assert M.max_rms(np.array([]), np.array([]), None) == (None, None)


def test_position_metrics():
    t = np.linspace(0, 1, 1001)
    p_d = np.zeros((t.size, 3))
    p = np.stack([0.2 * np.sin(2 * np.pi * t), np.zeros_like(t), np.zeros_like(t)], axis=1)
    out = M.position_metrics(t, p, p_d)
    assert out['pos_err_max'] == pytest.approx(0.2, rel=1e-4)
    assert out['pos_err_rms'] == pytest.approx(0.2 / math.sqrt(2), rel=1e-3)


def test_steady_state_window_finds_the_settling_time():
    st = SteadyState(rms_window_s=1.0, band_factor=2.0, hold_s=1.0, min_settle_s=0.5, max_settle_fraction=0.5,
                     trim_end_s=0.5)
    t = np.arange(0, 20, 0.01)
    e = np.where(t < 4.0, 1.0, 0.01) + 0.001 * np.sin(7 * t)
    w = M.steady_state_window(t, e, settings=st)
    # the centred 1 s RMS leaves the transient half a window after the step
    assert 4.0 < w.start_s <= 4.6
    assert w.end_s == pytest.approx(t[-1] - 0.5)
    assert 'auto' in w.rule
    # bursts every 0.8 s through the first half: never 1 s calm before the latest allowed start
    bursty = 1.0 + 10.0 * ((np.mod(t, 0.8) < 0.1) & (t < 10.5))
    w2 = M.steady_state_window(t, bursty, settings=st)
    assert w2.start_s == pytest.approx(t[-1] * 0.5, abs=0.02)
    assert 'did not settle' in w2.rule


def test_periodic_stats_counts_missing_against_the_expected_rate():
    from flap_tools.analysis.rates import periodic_stats
    t = (np.arange(1000) * 10_000_000).astype(np.int64)
    t = np.delete(t, [100, 101, 500])
    r = periodic_stats(t, 100.0, missing_factor=1.5)
    assert (r['missing'], r['missing_gaps']) == (3, 2)
    assert r['largest_gap_ms'] == pytest.approx(30.0)
    assert r['rate_hz'] == pytest.approx((t.size - 1) / 9.99)
    # without an expected rate the median stamp gap stands in
    assert periodic_stats(t, None, missing_factor=1.5)['missing'] == 3
    # a second publisher per stamp is expected; a third message at a stamp is a duplicate
    twice = np.sort(np.concatenate([t, t]))
    assert periodic_stats(twice, 100.0, 1.5, publishers=2)['duplicates'] == 0
    r2 = periodic_stats(np.sort(np.concatenate([t, t[::2]])), 100.0, 1.5, publishers=1)
    assert r2['duplicates'] == t[::2].size and r2['missing'] == 3
    # a rate twice the expected one: every gap half a period, nothing missing, +100 %
    r3 = periodic_stats(t, 50.0, 1.5)
    assert r3['missing'] == 0 and r3['rate_error'] == pytest.approx(r3['rate_hz'] / 50.0 - 1)


def test_saturation_fractions():
    v = {'a': np.array([-1.0, -1.0, 0.0, 1.0, 0.995, 0.5, 0.2, 0.0]), 'b': np.zeros(4)}
    out = M.saturation_fractions(v, {'a': (-1.0, 1.0)}, tolerance_fraction=0.01)
    assert out['a']['low'] == pytest.approx(2 / 8)
    assert out['a']['high'] == pytest.approx(2 / 8)
    assert 'b' not in out


def test_cycle_average_uses_whole_cycles_of_a_varying_frequency():
    t = np.arange(0, 3, 1e-4)
    ft, fv = np.array([0.0, 1.5]), np.array([10.0, 20.0])
    ph = M.stroke_phase(t, ft, fv)
    assert ph[-1] == pytest.approx(10 * 1.5 + 20 * (t[-1] - 1.5), rel=1e-6)
    sig = 0.7 + np.sin(2 * np.pi * ph)
    out = M.cycle_average(t, sig, ph)
    assert out['cycles'] == 43                    # 45 cycles minus the partial first and last
    assert out['mean'][0] == pytest.approx(0.7, abs=1e-3)


def test_synthetic_bag_known_metrics_with_given_window(synthetic_bag):
    m = M.analyze_bag(synthetic_bag, window=[3.0, 9.0])
    assert m['window_s'] == [3.0, 9.0]
    assert m['task'] == 'position'
    assert m['psi_max'] == pytest.approx(1 - math.cos(S.THETA_SS), rel=1e-9)
    assert m['psi_rms'] == pytest.approx(1 - math.cos(S.THETA_SS), rel=1e-9)
    assert m['pos_err_max'] == pytest.approx(S.E_P_AMP, rel=1e-3)
    assert m['pos_err_rms'] == pytest.approx(S.E_P_AMP / math.sqrt(2), rel=2e-3)   # 6 whole periods
    assert m['rates']['/flap/pose']['missing'] == len(S.POSE_DROPPED)
    assert m['rates']['/flap/pose']['count'] == int(S.DURATION_S * S.POSE_RATE_HZ) + 1 - len(S.POSE_DROPPED)
    assert m['rates']['/flap/aero/wrench']['rate_hz'] == pytest.approx(1000.0)
    # 25 % of the 1001 command samples at +bias_limit; [3, 9] s holds none of them
    assert m['saturation']['wing_bias_left']['total'] == 0.0
    full = M.analyze_bag(synthetic_bag, window=[0.0, 10.0])
    assert full['saturation']['wing_bias_left']['high'] == pytest.approx(251 / 1001)
    assert full['psi_max'] == pytest.approx(1 - math.cos(S.THETA_TRANSIENT))
    # aero wrench: cycle average and upsilon of force_z
    assert m['cycle_average']['mean']['force_z'] == pytest.approx(S.F_MEAN, abs=1e-6)
    # 6 s at 20 Hz = 120 cycles; the partial (or boundary) cycles at both ends are dropped
    assert m['cycle_average']['cycles'] in (118, 119)
    assert m['upsilon']['force_z'] == pytest.approx(math.sqrt(S.F_AMP / (math.pi * S.FREQ_HZ)), rel=0.01)
    assert m['upsilon']['force_x'] == 0.0


def test_synthetic_bag_automatic_window_starts_after_the_transient(synthetic_bag):
    m = M.analyze_bag(synthetic_bag)
    t0, t1 = m['window_s']
    assert S.T_STEP < t0 <= S.T_STEP + 1.0
    assert t1 == pytest.approx(S.DURATION_S, abs=0.01)
    assert 'auto' in m['window_rule'] and 'position error' in m['window_rule']
    assert m['psi_max'] == pytest.approx(1 - math.cos(S.THETA_SS), rel=1e-9)
    assert m['pos_err_max'] == pytest.approx(S.E_P_AMP, rel=1e-3)


def test_analyze_cli_json_and_report(synthetic_bag, tmp_path):
    out = tmp_path / 'ana'
    js = tmp_path / 'm.json'
    r = subprocess.run([sys.executable, '-m', 'flap_tools', 'analyze', str(synthetic_bag), '--window', '3,9',
                        '--json', str(js), '--out', str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert 'Psi MAX' in r.stdout and '[3.000, 9.000]' in r.stdout
    m = json.loads(js.read_text())
    for k in ('psi_max', 'psi_rms', 'pos_err_max', 'pos_err_rms', 'window_s'):
        assert k in m
    assert m['window_s'] == [3.0, 9.0]
    for name in ('attitude', 'path', 'commands', 'wrench', 'stroke_forces', 'span_distribution'):
        assert (out / f'{name}.png').stat().st_size > 5000
    html = (out / 'report.html').read_text()
    assert html.count('data:image/png;base64,') == 6
    md = (out / 'report.md').read_text()
    assert '![attitude](attitude.png)' in md and '| Psi MAX |' in md
    # every table row has as many cells as its header (no stray pipes in a cell)
    for block in md.split('\n\n'):
        rows = [r for r in block.split('\n') if r.startswith('|')]
        if rows:
            assert len({r.count('|') for r in rows}) == 1, block


def test_analyze_cli_rejects_a_bad_window(synthetic_bag):
    r = subprocess.run([sys.executable, '-m', 'flap_tools', 'analyze', str(synthetic_bag), '--window', '5,2',
                        '--no-plots'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert 'T1 must be after T0' in r.stderr


def test_analyze_bag_needs_no_matplotlib(synthetic_bag):
    code = ('import sys; from flap_tools.analysis.metrics import analyze_bag, upsilon; '
            f'm = analyze_bag({str(synthetic_bag)!r}); '
            'assert "matplotlib" not in sys.modules, "metrics imported matplotlib"; print(m["psi_max"])')
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert float(r.stdout) == pytest.approx(1 - math.cos(S.THETA_SS), rel=1e-9)
