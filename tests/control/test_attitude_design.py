"""Properties of the additions to the paper's attitude laws (flap_control.attitude, rate_filter):
tau3's boundary layer, the half-angle attitude error at the half turn, the feed-forward and the
rate filter's notch. Fast: no simulator."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_control.attitude import AttitudeErrors, AttitudeGains, Tau1, smooth_power
from flap_control.rate_filter import RateFilter
from flap_msgs_py.so3 import expm_so3

RHO = 0.5


@pytest.mark.parametrize('phi', [0.3, 1.0, 3.0])
def test_boundary_layer_is_smooth_odd_monotonic_and_meets_the_power_law_outside(phi):
    x = np.linspace(-20.0 * phi, 20.0 * phi, 4001)
    y = smooth_power(x, RHO, phi)
    assert np.allclose(y, -smooth_power(-x, RHO, phi))                 # odd
    slope = np.gradient(y, x)
    assert np.all(slope > 0.0)                                         # monotonic
    assert float(slope.max()) <= phi ** (RHO - 1.0) * (1.0 + 1e-3)     # bounded slope, largest at 0
    # the slope changes continuously (no kink at 0): neighbouring slopes differ by little
    assert float(np.max(np.abs(np.diff(slope)))) < 0.01 * float(slope.max())
    far = np.abs(x) > 10.0 * phi
    paper = np.sign(x) * np.abs(x) ** RHO
    assert np.allclose(y[far], paper[far], rtol=0.01)                  # the paper's term outside the layer


def test_zero_boundary_layer_is_the_papers_term():
    x = np.linspace(-3.0, 3.0, 61)
    assert np.array_equal(smooth_power(x, RHO, 0.0), np.sign(x) * np.abs(x) ** RHO)


def _errors(theta: float, form: str, axis=(0.0, 0.0, 1.0)):
    R_d = np.eye(3)
    R = expm_so3(theta * np.asarray(axis, dtype=float))
    z = np.zeros(3)
    return AttitudeErrors(R, z, R_d, z, z, np.ones(3), 11.0, form)


@pytest.mark.parametrize('form', ['half_angle', 'monotonic'])
def test_remedy_error_leaves_the_half_turn_where_the_papers_vanishes(form):
    thetas = np.linspace(0.05, math.pi - 1e-3, 200)
    paper = np.array([np.linalg.norm(_errors(t, 'paper').e_R) for t in thetas])
    fixed = np.array([np.linalg.norm(_errors(t, form).e_R) for t in thetas])
    # the paper's |e_R| = sin(theta) falls back to ~0 near the half turn (critical point at pi)
    assert paper[-1] < 0.01 * paper.max()
    # the remedy grows monotonically all the way and is largest near pi
    assert np.all(np.diff(fixed) > -1e-12)
    assert fixed[-1] > 1.5 * fixed[len(fixed) // 3]
    # same small-angle gain as the paper's
    assert abs(fixed[0] - paper[0]) < 0.01 * paper[0]
    # continuous in theta (no jump where a branch starts)
    assert float(np.max(np.abs(np.diff(fixed)))) < 0.05
    # and it points along the rotation axis (the torque turns the short way)
    e = _errors(math.pi - 0.05, form).e_R
    assert abs(e[2]) > 0.99 * np.linalg.norm(e)


def test_monotonic_error_is_the_papers_up_to_a_quarter_turn():
    for t in np.linspace(0.0, math.pi / 2 - 1e-3, 30):
        for axis in ((1.0, 0.0, 0.0), (0.0, 0.6, 0.8)):
            assert np.allclose(_errors(t, 'monotonic', axis).e_R, _errors(t, 'paper', axis).e_R)


def test_feed_forward_adds_the_desired_rate_torque_only_when_its_gain_is_set():
    R = expm_so3(np.array([0.1, -0.2, 0.3]))
    Om_d = np.array([0.0, 0.0, 1.5])
    args = (R, np.zeros(3), R, Om_d, np.zeros(3), 0.01)
    base = Tau1(AttitudeGains()).torque(*args)
    ff = Tau1(AttitudeGains(k_ff=(0.0, 0.0, 2.0))).torque(*args)
    assert np.allclose(ff - base, [0.0, 0.0, 3.0])


def _amplitude(rf: RateFilter, f_hz: float, dt_s: float = 1e-3, T_s: float = 4.0) -> float:
    y = []
    for k in range(int(T_s / dt_s)):
        t = k * dt_s
        y.append(rf.update(int(round(t * 1e9)), math.sin(2.0 * math.pi * f_hz * t), 0.0, 0.0)[0])
    tail = np.array(y[len(y) // 2:])
    return float(np.sqrt(2.0) * tail.std())


def test_notch_removes_its_frequency_and_passes_the_rest():
    f0 = 7.0
    wide = 2.0 * math.pi * 200.0          # low-pass far above, so the notch alone is seen
    notch = lambda: RateFilter(wide, 0.8, 1.0, (f0,), 2.0)  # noqa: E731
    assert _amplitude(notch(), f0) < 0.05
    assert _amplitude(notch(), f0 / 5.0) > 0.95
    assert _amplitude(notch(), f0 * 5.0) > 0.95
    plain = RateFilter(wide, 0.8, 1.0)
    assert _amplitude(plain, f0) > 0.95


def test_feed_forward_low_pass_passes_a_steady_rate_and_damps_the_loop_band():
    g = AttitudeGains(k_ff=(0.0, 1.0, 0.0), ff_cutoff_hz=(0.0, 2.0, 0.0))
    R, z, dt = np.eye(3), np.zeros(3), 0.01

    def ff_amplitude(f_hz, T_s=4.0):
        law, out = Tau1(g), []
        for k in range(int(T_s / dt)):
            w = np.array([0.0, 1.0 if f_hz == 0.0 else math.sin(2.0 * math.pi * f_hz * k * dt), 0.0])
            out.append(law.torque(R, w, R, w, z, dt)[1])     # Omega = Omega_d: the PD part is zero
        tail = np.array(out[len(out) // 2:])
        return float(tail.mean()) if f_hz == 0.0 else float(np.sqrt(2.0) * tail.std())

    assert abs(ff_amplitude(0.0) - 1.0) < 1e-6          # a steady desired rate passes in full
    assert ff_amplitude(0.5) > 0.9
    assert ff_amplitude(7.0) < 0.35                      # the 5-7 Hz loop band is damped


def test_lag_compensator_keeps_the_steady_torque_and_cuts_the_loop_band():
    from flap_control.attitude import LagCompensator

    def amplitude(f_hz, dt=0.01, T_s=20.0):
        lag, ys = LagCompensator((0.0, 2.0, 0.0), (0.0, 1.0, 0.0)), []
        for k in range(int(T_s / dt)):
            u = 1.0 if f_hz == 0.0 else math.sin(2.0 * math.pi * f_hz * k * dt)
            ys.append(lag.step(np.array([u, u, u]), dt))
        tail = np.array(ys[len(ys) // 2:])
        return tail.mean(axis=0) if f_hz == 0.0 else np.sqrt(2.0) * tail.std(axis=0)

    assert np.allclose(amplitude(0.0), 1.0)                        # unity at DC on every axis
    hf = amplitude(7.0)
    assert hf[0] == pytest.approx(1.0, abs=1e-3) and hf[2] == pytest.approx(1.0, abs=1e-3)   # axes without a lag
    assert 0.45 < hf[1] < 0.6                                      # pole/zero = 0.5 far above the corners
