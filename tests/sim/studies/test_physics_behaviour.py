"""Physics behaviour of the simulator seen through the studies, on reduced runs:
body fixed, few cycles. The full studies (`flap study NAME`) are not tests; these run a handful of
their cases. Each test prints what it measured (pytest -s shows it)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_sim.studies.cli import make_context
from flap_sim.studies.core import run_cases
from flap_sim.studies.induced_delay import row_for as delay_row
from flap_sim.studies.params import load_study_params
from flap_sim.studies.passive_rotation import summarize
from flap_sim.studies.trim import hover_frequency, trim_snippet
from flap_sim.studies.wrench import wrench_row


def _quick_params():
    p = load_study_params()
    # short: settle 0.3 s (at least 4 cycles), average 4 whole cycles
    return dict(p, settle_cycles=4, settle_min_s=0.3, average_cycles=4, record_cycles=0)


def _run(robot, freqs, study='test', params=None, jobs=1, **kw):
    ctx = make_context(study, params or _quick_params(), robot=robot, progress=False)
    specs = [ctx.spec(i, f'{f:g}Hz', f, **kw) for i, f in enumerate(freqs)]
    results = run_cases(specs, jobs=jobs, progress=False)
    for r in results:
        assert not hasattr(r, 'reason'), f'case failed: {getattr(r, "reason", "")}'
    return ctx, results


@pytest.fixture(scope='module')
def xwing_sweep():
    """The default robot at 10, 15 and 20 Hz, zero bias, body fixed."""
    return _run(None, [10.0, 15.0, 20.0])


def test_passive_pitch_lags_stroke_and_grows_with_frequency(xwing_sweep):
    ctx, (r10, r15, _r20) = xwing_sweep
    s10, s15 = summarize(r10), summarize(r15)
    for a, b in zip(s10, s15):
        print(f"{a['wing']}: 10 Hz amplitude {a['pitch_amplitude_deg']:.1f} deg lag {a['pitch_lag_deg']:.1f} deg; "
              f"15 Hz amplitude {b['pitch_amplitude_deg']:.1f} deg lag {b['pitch_lag_deg']:.1f} deg")
        # the pitch follows the stroke angle with a lag (between the inertial 0 and the
        # quasi-steady aerodynamic 90 deg, see signals.pitch_lag) ...
        assert 0.0 < a['pitch_lag_deg'] < 90.0 and 0.0 < b['pitch_lag_deg'] < 90.0
        # ... and the deflection grows with the flapping frequency
        assert b['pitch_amplitude_rad'] > a['pitch_amplitude_rad'] * 1.05


def test_tail_force_fundamental_is_twice_stroke_frequency(xwing_sweep):
    ctx, results = xwing_sweep
    for r in results:
        row = delay_row(r)
        print(f"{r.spec.freq_hz:g} Hz: tail |F| harmonics f {row['tail_force_h1_N']:.2e} N, "
              f"2f {row['tail_force_h2_N']:.2e} N, dominant {row['tail_force_dominant_harmonic']}")
        assert row['tail_force_dominant_harmonic'] == 2


def test_wake_delay_falls_as_frequency_rises(xwing_sweep):
    ctx, results = xwing_sweep
    rows = [delay_row(r) for r in results]
    d = [row['delay_s'] for row in rows]
    print('delay (ms) at 10/15/20 Hz:', [round(1e3 * x, 2) for x in d])
    assert all(math.isfinite(x) and x > 0 for x in d)
    assert d[0] > d[1] > d[2]
    # the rate diminishes: the drop from 10 to 15 Hz exceeds the drop from 15 to 20 Hz
    assert (d[0] - d[1]) > (d[1] - d[2])


def test_config_f_hover_is_where_thrust_meets_weight():
    """The robot config carries the trim study's f_hover: thrust straddles the weight around it."""
    ctx0 = make_context('trim', _quick_params(), progress=False)
    f_h = ctx0.robot.f_hover_hz
    lo, hi = ctx0.robot.band_hz
    assert (lo, hi) == pytest.approx((f_h - 2.0, f_h + 4.0), abs=1e-3)
    ctx, results = _run(None, [f_h - 1.0, f_h + 1.0], study='trim')
    T = [wrench_row(r)['force_z_N'] for r in results]
    W = ctx.robot.weight_N
    print(f'f_hover {f_h:.2f} Hz: thrust {T[0]:.4f} N at {f_h - 1:.2f} Hz, {T[1]:.4f} N at {f_h + 1:.2f} Hz, weight {W:.4f} N')
    assert T[0] < W < T[1]


def test_hummingbird_builds_and_flaps_with_plausible_lift():
    ctx0 = make_context('t', _quick_params(), robot='hummingbird', progress=False)
    f = ctx0.robot.f_hover_hz
    ctx, (r,) = _run('hummingbird', [f])
    assert ctx.robot.tails == () and not ctx.robot.has_rudder and len(ctx.robot.wings) == 2
    lift = wrench_row(r)['force_z_N']
    W = ctx.robot.weight_N
    amp = {c: 0.5 * (s.max() - s.min()) for c, s in r.stroke_rad.items()}
    pitch = {w: 0.5 * (p.max() - p.min()) for w, p in r.pitch_dev_rad.items()}
    print(f'hummingbird at {f:g} Hz: mean lift {lift:.4f} N vs weight {W:.4f} N (L/W {lift / W:.2f}); '
          f'stroke half-amplitudes {amp}; pitch half-amplitudes {pitch}')
    assert 0.5 * W < lift < 2.0 * W
    assert all(a > 1.0 for a in amp.values())            # ~75 deg each wing
    assert all(p > math.radians(10) for p in pitch.values())
    # left/right symmetric: no mean side force or roll/yaw torque to speak of
    row = wrench_row(r)
    assert abs(row['force_y_N']) < 0.05 * W


@pytest.mark.slow
def test_trim_study_finds_hover_frequency_reported_beside_weight():
    """Thrust against frequency 5..25 Hz beside the weight; the hover frequency where they meet
    agrees with the one the robot config carries."""
    p = _quick_params()
    freqs = np.arange(5.0, 25.01, 2.0)
    ctx, results = _run(None, freqs, study='trim', params=p, jobs=2)
    rows = []
    for r in results:
        row = {'freq_hz': r.spec.freq_hz}
        row.update(wrench_row(r))
        rows.append(row)
    W = ctx.robot.weight_N
    for row in rows:
        print(f"{row['freq_hz']:5.1f} Hz  thrust {row['force_z_N']:8.4f} N  weight {W:.4f} N  T/W {row['force_z_N'] / W:5.2f}")
    f_h = hover_frequency([r['freq_hz'] for r in rows], [r['force_z_N'] for r in rows], W)
    assert f_h is not None
    sn = trim_snippet(ctx, rows, 'test')
    assert sn['trim']['frequency_band'] == pytest.approx([f_h - 2.0, f_h + 4.0], abs=1e-2)
    print(f'hover frequency {f_h:.2f} Hz (config: {ctx.robot.f_hover_hz:.2f} Hz)')
    assert abs(f_h - ctx.robot.f_hover_hz) < 1.0


def test_study_writes_csv_png_and_decodable_mcap(tmp_path):
    """A reduced trim study end to end: CSV with units in the header, a PNG, and an MCAP that an
    independent decoder (mcap-ros2-support) reads, with one case status per frequency."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from flap_sim.studies.cli import run_study
    from flap_sim.studies.output import read_csv

    p = _quick_params()
    p['trim'] = dict(p['trim'], freq_min_hz=11.0, freq_max_hz=13.0, freq_step_hz=2.0, search_max_hz=13.0)
    p['record_cycles'] = 1
    ctx = make_context('trim', p, out_dir=tmp_path, jobs=1, progress=False)
    out = run_study(ctx, write_config=False)
    rows = read_csv(out.csv)
    assert [float(r['freq_hz']) for r in rows] == [11.0, 13.0]
    assert {'force_z_N', 'torque_y_Nm', 'upsilon_force_z_sqrtNs', 'thrust_rotational_N'} <= set(rows[0])
    assert out.png.stat().st_size > 10_000
    seen = {}
    with open(out.bag / 'trim.mcap', 'rb') as fh:
        for _schema, channel, _message, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen.setdefault(channel.topic, []).append(msg)
    cases = seen['/flap/study/cases']
    assert [c.status[0].name for c in cases] == ['11Hz', '13Hz']
    assert float(dict((kv.key, kv.value) for kv in cases[0].status[0].values)['force_z_N']) == pytest.approx(
        float(rows[0]['force_z_N']), rel=1e-6)
    assert len(seen['/flap/aero/wrench']) > 100 and len(seen['/flap/joint_states']) == len(seen['/flap/aero/wrench'])


def test_bias_and_rudder_torque_signs_match_the_allocation():
    """The averaged_wrench / rudder_wrench cases at f_hover: dorsal biases on both sides pitch the
    robot positively about body Y (hence config/control.yaml's k_pitch = +1), left-ventral /
    right-dorsal yaw it positively about Z (k_yaw > 0), a negative rudder angle rolls it positively
    about X (k_roll < 0, rudder_sign +1)."""
    from flap_control.allocation import Allocation

    ctx = make_context('averaged_wrench', _quick_params(), progress=False)
    f = ctx.robot.f_hover_hz
    q = math.pi / 8
    cases = {'e': {}, 'b': dict(zip(('bias_left_rad', 'bias_right_rad'), Allocation.biases(q, 0.0, math.pi / 4))),
             'h': dict(zip(('bias_left_rad', 'bias_right_rad'), Allocation.biases(-q, 0.0, math.pi / 4))),
             'd': dict(zip(('bias_left_rad', 'bias_right_rad'), Allocation.biases(0.0, -q, math.pi / 4))),
             'f': dict(zip(('bias_left_rad', 'bias_right_rad'), Allocation.biases(0.0, q, math.pi / 4))),
             'r-': {'rudder_rad': -math.pi / 4}, 'r+': {'rudder_rad': math.pi / 4}}
    specs = [ctx.spec(i, k, f, **kw) for i, (k, kw) in enumerate(cases.items())]
    res = dict(zip(cases, run_cases(specs, jobs=1, progress=False)))
    tau = {k: np.array([wrench_row(r)[f'torque_{a}_Nm'] for a in 'xyz']) for k, r in res.items()}
    for k, t in tau.items():
        print(f'{k:>2}: torque {np.round(1e3 * t, 3)} mN m')
    assert tau['b'][1] > tau['e'][1] > tau['h'][1]
    assert tau['f'][2] > tau['e'][2] > tau['d'][2]
    assert tau['r-'][0] > tau['e'][0] > tau['r+'][0]
