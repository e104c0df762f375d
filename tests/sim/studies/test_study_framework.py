"""The study framework without the simulator: parameters, grids, signal statistics, trim maths, CSV."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_msgs_py.config import ConfigError
from flap_sim.studies import params as P
from flap_sim.studies.output import read_csv, write_csv
from flap_sim.studies.signals import dominant_harmonic, fundamental, pitch_lag, upsilon
from flap_sim.studies.trim import hover_frequency


def test_config_loads_and_has_paper_cases():
    p = P.load_study_params()
    assert p['strip_velocity'] in P.STRIP_VELOCITY_CHOICES
    freqs = [c['freq_hz'] for c in p['passive_rotation']['cases']]
    assert freqs == [10.0, 15.0, 15.0]
    side = p['passive_rotation']['cases'][2]['wind_mps']
    assert side[2] == 0.0 and math.hypot(side[0], side[1]) > 0.0   # in the stroke plane (stroke axis: world Z)
    assert len(p['averaged_wrench']['pitch_commands']) * len(p['averaged_wrench']['yaw_commands']) == 9
    assert len(p['rudder_wrench']['roll_commands']) == 7
    assert p['rudder_wrench']['roll_commands'][0] == pytest.approx(-3 * math.pi / 8)


def test_bad_config_names_key_and_fix(tmp_path):
    text = (P.config_path('studies.yaml').read_text().replace('speed: 1.0', 'speed: "1.0 rad"'))
    bad = tmp_path / 'studies.yaml'
    bad.write_text(text)
    with pytest.raises(ConfigError, match=r"free_flow\.speed.*Fix"):
        P.load_study_params(bad)


def test_sweep_covers_paper_band_and_robot_band():
    p = P.load_study_params()
    f = P.sweep_frequencies(p, 2.0, f_hover_hz=19.4, band_above_hz=4.0)
    assert f[0] == 5.0 and np.allclose(np.diff(f), 2.0)
    assert f[-1] >= 23.4 and f[-2] < 23.4
    f = P.sweep_frequencies(p, 1.0, f_hover_hz=None, band_above_hz=4.0)
    assert f[-1] == 19.0 and len(f) == 15


def test_case_timing_whole_cycles():
    p = P.load_study_params()
    t = P.case_timing(p, 5.0)
    assert t.settle_s >= p['settle_min_s'] and (t.settle_s * 5.0) == pytest.approx(round(t.settle_s * 5.0))
    assert t.average_s == pytest.approx(p['average_cycles'] / 5.0)


def test_upsilon_of_constant_is_zero_and_of_sine_known():
    dt = 1e-4
    assert upsilon(np.full(1000, 3.0), dt) < 1e-6  # round-off only
    f = 10.0
    t = np.arange(0, 1.0, dt)
    # sum of (sin(wt)) dt over half a cycle = 2 / w; upsilon = sqrt(2 / w)
    assert upsilon(np.sin(2 * math.pi * f * t), dt) == pytest.approx(math.sqrt(2 / (2 * math.pi * f)), rel=1e-3)


def test_pitch_lag_detects_delay_and_sign():
    f = 12.0
    t = np.arange(0, 3 / f, 1e-4)
    w = 2 * math.pi * f
    stroke = 0.4 * np.sin(w * t) + 0.4
    for lag_deg, sign in ((20.0, -1.0), (60.0, 1.0), (-10.0, -1.0)):
        dev = sign * 0.6 * np.sin(w * t - math.radians(lag_deg))
        r = pitch_lag(stroke, dev, t, f)
        assert math.degrees(r['lag_rad']) == pytest.approx(lag_deg, abs=0.1)
        assert r['sign'] == sign
        assert r['amplitude_rad'] == pytest.approx(0.6, rel=1e-3)
        assert r['lag_s'] == pytest.approx(math.radians(lag_deg) / w, rel=1e-3)


def test_dominant_harmonic_and_fundamental():
    f = 8.0
    t = np.arange(0, 4 / f, 1e-4)
    x = 0.1 * np.sin(2 * math.pi * f * t) + 0.5 * np.sin(2 * 2 * math.pi * f * t + 0.3) + 2.0
    assert dominant_harmonic(x, t, f) == 2
    amp, ph = fundamental(x, t, f, 2)
    assert amp == pytest.approx(0.5, rel=1e-6) and ph == pytest.approx(0.3, abs=1e-6)


def test_hover_frequency_interpolates_first_crossing():
    f = [5, 10, 15, 20, 25]
    T = [0.01, 0.05, 0.15, 0.35, 0.55]
    assert hover_frequency(f, T, 0.25) == pytest.approx(17.5)
    assert hover_frequency(f, T, 1.0) is None


def test_csv_roundtrip_has_header_and_units(tmp_path):
    path = write_csv(tmp_path / 'x.csv', ['freq_hz', 'force_z_N'], [{'freq_hz': 5.0, 'force_z_N': 0.125}])
    rows = read_csv(path)
    assert list(rows[0]) == ['freq_hz', 'force_z_N'] and float(rows[0]['force_z_N']) == 0.125


def test_flight_block_written_in_place_and_rest_kept(tmp_path, repo_root):
    from flap_sim.robot import load_robot
    from flap_sim.studies.trim import write_flight_block
    src = repo_root / 'config' / 'robots' / 'hummingbird.yaml'
    cfg = tmp_path / 'hb.yaml'
    cfg.write_text(src.read_text())
    snippet = {'trim': {'f_hover': 27.345, 'frequency_band': [25.345, 31.345], 'band_below': 2.0, 'band_above': 4.0,
                        'weight': 0.1177, 'strip_velocity': 'strip_point', 'found_by': 'flap study trim',
                        'date_utc': '2026-01-01T00:00Z'}}
    write_flight_block(cfg, snippet)
    r = load_robot(cfg)
    assert r.f_hover_hz == pytest.approx(27.345) and r.frequency_band_hz == pytest.approx((25.345, 31.345))
    src_lines = src.read_text().splitlines()
    before = src_lines[:src_lines.index('  flight:') + 1]      # everything up to the flight block
    after = cfg.read_text().splitlines()
    assert after[:len(before)] == before
    assert any('f_hover: 27.345 Hz' in ln for ln in after[len(before):])


def test_hummingbird_strip_table_is_made_from_its_outline(tmp_path, repo_root):
    from flap_sim.studies.outline import load_outline, write_table
    out = write_table(load_outline('robots/hummingbird/wing_outline.yaml'), tmp_path / 'wing.csv')
    assert out.read_text() == (repo_root / 'config' / 'robots' / 'hummingbird' / 'wing.csv').read_text()


def test_cli_bad_robot_names_the_fix(capsys):
    from flap_sim.studies import main
    assert main(['trim', '--robot', 'no_such_robot', '--quiet']) == 2
    err = capsys.readouterr().err
    assert 'no_such_robot' in err and 'Fix' in err


def test_delay_against_inverse_square_recovers_the_law():
    from flap_sim.studies.induced_delay import inverse_square_table
    f = np.array([5.0, 8.0, 12.0, 19.0])
    rows = [{'freq_hz': fi, 'delay_s': 27.0 / fi ** 2} for fi in f] + [{'freq_hz': 30.0, 'delay_s': float('nan')}]
    table, fit = inverse_square_table(rows)
    assert fit['n'] == 4 and fit['k_s_hz2'] == pytest.approx(27.0) and fit['exponent'] == pytest.approx(2.0)
    assert fit['r2'] == pytest.approx(1.0) and max(abs(r['residual_rel']) for r in table) < 1e-12
    _, fit1 = inverse_square_table([{'freq_hz': fi, 'delay_s': 5.0 / fi} for fi in f])
    assert fit1['exponent'] == pytest.approx(1.0) and fit1['r2'] < 0.99
