"""Unit tests of the flap_control algorithms (docs/model.md section 4), numpy only, no ROS."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_msgs_py import so3
from flap_control.allocation import Allocation, load_allocation
from flap_control.attitude import AttitudeGains, Tau1, Tau2, Tau3, make_attitude_controller
from flap_control.desired_attitude import DesiredAttitude, tilt_rotation
from flap_control.eso import ExtendedStateObserver
from flap_control.params import attitude_gains, load_all
from flap_control.rate_filter import RateFilter, cutoff_3db_hz
from flap_control.thrust import ThrustToFrequency
from flap_control.tracker import DifferentialTracker
from flap_control.trajectory import Ut1, make_trajectory_controller

RNG = np.random.default_rng(7)


def random_rotation(rng=RNG):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    from flap_msgs_py.conversions import quat_to_rot
    return quat_to_rot(q)


# ---------------------------------------------------------------- SO(3)
def test_hat_vee_inverse_and_cross_product():
    for _ in range(20):
        w, v = RNG.normal(size=3), RNG.normal(size=3)
        assert np.allclose(so3.vee(so3.hat(w)), w)
        assert np.allclose(so3.hat(w) @ v, np.cross(w, v))
        assert np.allclose(so3.hat(w).T, -so3.hat(w))


def test_psi_zero_at_target_and_bounded_by_two():
    for _ in range(200):
        R, Rd = random_rotation(), random_rotation()
        assert so3.psi(R, R) == pytest.approx(0.0, abs=1e-12)
        p = so3.psi(R, Rd)
        assert -1e-12 <= p <= 2.0 + 1e-12
        # G = I: Psi = 1 - cos(angle)
        ang = math.acos(max(-1.0, min(1.0, (np.trace(Rd.T @ R) - 1.0) / 2.0)))
        assert p == pytest.approx(1.0 - math.cos(ang), abs=1e-9)
    # the maximum 2 is reached at a half turn
    assert so3.psi(so3.expm_so3([0.0, math.pi, 0.0]), np.eye(3)) == pytest.approx(2.0)
    Rs = np.stack([random_rotation() for _ in range(5)])
    Rds = np.stack([random_rotation() for _ in range(5)])
    assert np.allclose(so3.psi_series(Rs, Rds), [so3.psi(a, b) for a, b in zip(Rs, Rds)])


def test_e_R_is_gradient_direction_of_psi():
    # small rotation about body axis w: e_R ~ w for R = R_d exp(hat(w))
    Rd = random_rotation()
    w = np.array([0.01, -0.02, 0.015])
    R = Rd @ so3.expm_so3(w)
    assert np.allclose(so3.e_R(R, Rd), w, atol=1e-5)
    assert np.allclose(so3.e_R(Rd, Rd), 0.0)


def test_e_omega_and_alpha_d_zero_when_tracking():
    R = random_rotation()
    Om = RNG.normal(size=3)
    assert np.allclose(so3.e_Omega(R, R, Om, Om), 0.0)
    # alpha_d with R = R_d is Omega_d_dot - Omega x Omega_d = Omega_d_dot when Omega = Omega_d
    a = RNG.normal(size=3)
    assert np.allclose(so3.alpha_d(R, R, Om, Om, a), a)


# ---------------------------------------------------------------- rate filter
def _filter_gain(f_hz, w_n, zeta, dt_s=1e-3, jitter=0.0):
    flt = RateFilter(w_n, zeta, max_gap_s=1.0)
    rng = np.random.default_rng(1)
    t = 0.0
    n = int(3.0 / dt_s)
    ts, ys, us = [], [], []
    t_ns = 0
    for _ in range(n):
        u = math.sin(2 * math.pi * f_hz * t)
        y = flt.update(t_ns, u, 0.0, 0.0)[0]
        ts.append(t); ys.append(y); us.append(u)
        step = dt_s * (1.0 + jitter * rng.uniform(-1, 1))
        t_ns += int(round(step * 1e9))
        t = t_ns * 1e-9
    ts, ys = np.array(ts), np.array(ys)
    keep = ts > 1.5
    # amplitude via least squares on sin/cos
    A = np.stack([np.sin(2 * math.pi * f_hz * ts[keep]), np.cos(2 * math.pi * f_hz * ts[keep])], axis=1)
    coef, *_ = np.linalg.lstsq(A, ys[keep], rcond=None)
    return float(np.hypot(*coef))


def test_filter_dc_gain_and_3db_point():
    cfg = load_all()['filter_node']
    w_n, zeta = cfg['w_n'], cfg['zeta']
    assert w_n == pytest.approx(2 * math.pi * 8)
    flt = RateFilter(w_n, zeta)
    out = None
    for k in range(2000):
        out = flt.update(k * 1_000_000, 1.0 if k else 0.0, -2.0 if k else 0.0, 0.5 if k else 0.0)
    assert np.allclose(out, (1.0, -2.0, 0.5), atol=1e-9)          # DC gain 1
    f3 = cutoff_3db_hz(w_n, zeta)
    assert 6.5 < f3 < 7.5                                            # 0.871 w_n for zeta = 0.8
    g = _filter_gain(f3, w_n, zeta)
    assert g == pytest.approx(1 / math.sqrt(2), rel=0.01)
    for f in (0.3 * f3, 3.0 * f3):          # the whole magnitude curve follows H(s)
        x = 2 * math.pi * f / w_n
        assert _filter_gain(f, w_n, zeta) == pytest.approx(1 / math.hypot(1 - x * x, 2 * zeta * x), rel=0.02)
    # irregular stamps (+-40 % jitter): same response since the discretisation uses each dt
    assert _filter_gain(f3, w_n, zeta, jitter=0.4) == pytest.approx(1 / math.sqrt(2), rel=0.02)


# ---------------------------------------------------------------- ESO
def test_eso_converges_on_double_integrator_with_constant_disturbance():
    p = load_all()['eso_node']
    m, g = 0.027, 9.81
    eso = ExtendedStateObserver(p['G_p'], p['G_v'], p['G_z'], p['rho_e'], m, g)
    d = np.array([0.004, -0.003, 0.006])        # N, constant disturbance force
    x, v = np.array([0.0, 0.0, 1.5]), np.zeros(3)
    dt = 1e-3
    for k in range(8000):
        t = k * dt
        # commanded m/s^2: cancels the (unknown to the ESO) disturbance plus a bounded excitation
        u = np.array([0, 0, g]) - d / m + np.array([0.3 * math.sin(t), -0.2 * math.cos(2 * t), 0.5 * math.sin(0.5 * t)])
        eso.set_input(u)
        a = u - g * np.array([0, 0, 1.0]) + d / m
        x = x + dt * v          # same explicit Euler as the observer
        v = v + dt * a
        po, vo, z = eso.update((k + 1) * 1_000_000, *x)
    assert np.allclose(z, d, atol=2e-4)          # 5 % of the disturbance
    assert np.allclose(vo, v, atol=2e-3)
    # explicit Euler on the newest sample: p_o trails p by about one sample of motion
    assert np.all(np.abs(np.array(po) - x) <= 2 * dt * np.abs(v) + 1e-4)


# ---------------------------------------------------------------- attitude controllers
def test_tau2_tau3_reduce_to_tau1_with_extra_gains_zero():
    base = attitude_gains(load_all()['attitude_node'])
    zero = AttitudeGains(G=base.G, c=base.c, k_R=base.k_R, k_Omega=base.k_Omega, delta_b=0.0, eps=base.eps,
                         k_J=0.0, sigma=base.sigma, J0=0.0, k_v=0.0, rho_v=base.rho_v)
    t1, t2, t3 = Tau1(zero), Tau2(zero), Tau3(zero)
    full2, full3 = Tau2(base), Tau3(base)
    for _ in range(20):
        R, Rd = random_rotation(), random_rotation()
        Om, Omd, Omdd = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
        a = t1.torque(R, Om, Rd, Omd, Omdd, 0.01)
        assert np.allclose(t2.torque(R, Om, Rd, Omd, Omdd, 0.01), a)
        assert np.allclose(t3.torque(R, Om, Rd, Omd, Omdd, 0.01), a)
        # with the paper gains the extra terms are not zero (the test could fail)
        assert not np.allclose(full3.torque(R, Om, Rd, Omd, Omdd, 0.01), Tau1(base).torque(R, Om, Rd, Omd, Omdd, 0.01))
        full2.torque(R, Om, Rd, Omd, Omdd, 0.01)
    assert not np.allclose(full2.Jbar, base.J0 * np.eye(3))      # adaptation moved Jbar
    assert np.allclose(full2.Jbar, full2.Jbar.T)
    with pytest.raises(ValueError, match='tau1'):
        make_attitude_controller('tau9', base)


def _hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def test_tau2_jbar_update_is_the_model_law_term_by_term():
    """One step inside the projection bounds is J + dt k_J/2 (-a e^T - e a^T + W W^T hat(e) - hat(e) W W^T
    - 2 sigma J) (docs/model.md 4.3), written here independently of attitude.py; tau uses the Jbar before it."""
    base = attitude_gains(load_all()['attitude_node'])
    g = AttitudeGains(G=base.G, c=base.c, k_R=base.k_R, k_Omega=base.k_Omega, delta_b=base.delta_b, eps=base.eps,
                      k_J=base.k_J, sigma=base.sigma, J0=1.0, J_min=1e-9, J_max=1e3, k_v=base.k_v, rho_v=base.rho_v)
    ctl = Tau2(g)                               # J0 = 1: ten steps stay well inside the bounds
    J = np.eye(3)
    dt = 0.01
    for _ in range(10):
        R, Rd = random_rotation(), random_rotation()
        Om, Omd, Omdd = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
        tau = ctl.torque(R, Om, Rd, Omd, Omdd, dt)
        e = ctl.last_errors
        Q = R.T @ Rd
        assert np.allclose(e.alpha_d, Q @ Omdd - np.cross(Om, Q @ Omd))
        assert np.allclose(e.e_A, e.e_Omega + g.c * e.e_R)
        eA, ad = e.e_A, e.alpha_d
        v1 = -g.delta_b ** 2 * eA / (g.delta_b * np.linalg.norm(eA) + g.eps)
        assert np.allclose(tau, Tau1(g).pd(e) + v1 + np.cross(Om, J @ Om) + J @ ad)
        WW = np.outer(Om, Om)
        J = J + dt * g.k_J / 2 * (-np.outer(ad, eA) - np.outer(eA, ad) + WW @ _hat(eA) - _hat(eA) @ WW
                                  - 2 * g.sigma * J)
        assert np.allclose(ctl.Jbar, J, rtol=1e-9, atol=1e-15)


def test_tau2_jbar_stays_positive_definite_and_bounded_under_rocking_rate():
    """The closed-loop failure: the filtered body rate rocks +-3..10 rad/s at the flapping frequency and
    e_A with it; the unprojected law then makes Jbar indefinite and large (in the simulator its largest
    eigenvalue reached 4.6 kg m^2 and Omega x Jbar Omega |tau| ~ 400). The projected Jbar must stay
    symmetric with eigenvalues in [J_min, J_max] and keep the feed-forward terms small. The paper's set:
    the default one adds a (filtered) desired-rate feed-forward that would sit in the difference below."""
    g = attitude_gains(load_all(overrides={'attitude_node': {'gain_set': 'paper'}})['attitude_node'])
    assert 0.0 < g.J_min <= g.J0 <= g.J_max
    dt, f = 0.01, 16.0                        # control period; flapping frequency (Hz)
    ctl = Tau2(g)
    raw = g.J0 * np.eye(3)                    # the law without the projection, for comparison
    raw_min, raw_max = np.inf, -np.inf
    for k in range(1000):
        t = k * dt
        ph = 2 * math.pi * f * t
        Om = np.array([3.0 * math.sin(ph), 10.0 * math.sin(ph + 1.0), 6.0 * math.sin(ph + 2.0)]) + [0.3, -0.2, 0.1]
        R = so3.expm_so3([0.2 * math.sin(ph + 0.5), 0.3 * math.sin(ph), 0.1 * math.cos(0.7 * t)])
        Omd = np.array([0.5 * math.sin(t), 0.0, 0.2])
        Omdd = np.array([0.5 * math.cos(t), 2.0 * math.sin(3.0 * t), 0.0])
        tau = ctl.torque(R, Om, np.eye(3), Omd, Omdd, dt)
        e = ctl.last_errors
        ff = tau - Tau1(g).pd(e) - ctl.robust_term(e.e_A)             # Omega x Jbar Omega + Jbar alpha_d
        assert np.linalg.norm(ff) <= g.J_max * (np.linalg.norm(Om) ** 2 + np.linalg.norm(e.alpha_d)) + 1e-12
        assert np.allclose(ctl.Jbar, ctl.Jbar.T, atol=0.0)
        w = np.linalg.eigvalsh(ctl.Jbar)
        assert w[0] >= g.J_min * (1 - 1e-9) and w[-1] <= g.J_max * (1 + 1e-9), (t, w)
        WW, H = np.outer(Om, Om), _hat(e.e_A)
        raw = raw + dt * g.k_J / 2 * (-np.outer(e.alpha_d, e.e_A) - np.outer(e.e_A, e.alpha_d) + WW @ H - H @ WW
                                      - 2 * g.sigma * raw)
        wr = np.linalg.eigvalsh(raw)
        raw_min, raw_max = min(raw_min, wr[0]), max(raw_max, wr[-1])
    # the input does drive the unprojected law out of the bounds (so this test exercises the projection)
    assert raw_min < 0.0 and raw_max > 10 * g.J_max, (raw_min, raw_max)


def test_attitude_gains_reject_inertia_bounds_that_do_not_hold_J0():
    from flap_msgs_py.config import ConfigError
    p = dict(load_all()['attitude_node'])
    for bad in ({'J_min': 2 * p['J0']}, {'J_max': 0.5 * p['J0']}):
        with pytest.raises(ConfigError, match='J0'):
            attitude_gains({**p, **bad})
    with pytest.raises(ValueError, match='J_min'):
        AttitudeGains(J_min=1e-3, J_max=1e-4)


def test_tau1_restores_attitude_on_rigid_body():
    g = attitude_gains(load_all()['attitude_node'])
    J = np.diag([1.5e-5, 1.5e-5, 0.6e-5])
    for ctl in (Tau1(g), Tau2(g), Tau3(g)):
        R = so3.expm_so3([0.6, -0.4, 0.3])
        Om = np.zeros(3)
        dt = 1e-3
        for k in range(3000):
            tau = ctl.torque(R, Om, np.eye(3), np.zeros(3), np.zeros(3), dt) * 1e-4
            Om = Om + dt * np.linalg.solve(J, tau - np.cross(Om, J @ Om))
            R = so3.orthonormalize(R @ so3.expm_so3(Om * dt))
        assert so3.psi(R, np.eye(3)) < 0.01 * so3.psi(so3.expm_so3([0.6, -0.4, 0.3]), np.eye(3)), ctl.name


# ---------------------------------------------------------------- trajectory
def test_trajectory_controllers_hover_equilibrium_and_integral_bound():
    p = load_all()['trajectory_node']
    m, g = 0.027, 9.81
    z0 = np.zeros(3)
    for name in ('u_t1', 'u_t2', 'u_t3'):
        c = make_trajectory_controller(name, p[name], m, g)
        u = c.u_t(np.zeros(3), z0, z0, np.zeros(3), z0, z0, np.eye(3), 0.01)
        assert np.allclose(u, [0, 0, g]), name          # at the target: hover thrust
        u = c.u_t(np.zeros(3), z0, z0, np.array([0, 0, 1.0]), z0, z0, np.eye(3), 0.01)
        assert u[2] > g, name                             # below target: more thrust
    c = Ut1(p['u_t1'], m, g)
    for _ in range(5000):
        c.u_t(np.zeros(3), z0, z0, np.array([5.0, 0, 0]), z0, z0, np.eye(3), 0.01)
    assert np.linalg.norm(c.e_I) <= p['u_t1']['e_Ib'] + 1e-9
    assert np.linalg.norm(c.e_I) > 0.9 * p['u_t1']['e_Ib']
    # disturbance estimate is compensated: z/m subtracted
    c.reset()
    u = c.u_t(np.zeros(3), z0, np.array([0, 0, m * 1.0]), np.zeros(3), z0, z0, np.eye(3), 0.0)
    assert u[2] == pytest.approx(g - 1.0)


def test_desired_attitude_tilt_heading_and_guards():
    da = DesiredAttitude([1, 0, 0], 1e-9, 1e-3, 1e-3)
    u = np.array([1.0, 0.0, 9.81])
    Rd = da(u, np.array([0.0, 1.0, 0.0]))
    assert so3.is_rotation(Rd, 1e-9)
    assert np.allclose(Rd[:, 2], u / np.linalg.norm(u))         # body Z along u_t
    x_h = Rd[:2, 0] / np.linalg.norm(Rd[:2, 0])
    assert np.allclose(x_h, [0.0, 1.0], atol=1e-9)               # d_T = X faces the velocity
    lat = DesiredAttitude([0, 1, 0], 1e-9, 1e-3, 1e-3)
    Rl = lat(np.array([0, 0, 9.81]), np.array([1.0, 0.0, 0.0]))
    assert np.allclose(Rl[:, 1], [1.0, 0.0, 0.0], atol=1e-9)     # d_T = Y faces the velocity
    # guards: zero thrust keeps the last tilt, zero velocity the last heading, opposite e3 is a rotation
    R_keep = da(np.zeros(3), np.zeros(3))
    assert np.allclose(R_keep, Rd)
    R_flip = tilt_rotation(np.array([0.0, 0.0, -1.0]), 1e-9)
    assert so3.is_rotation(R_flip, 1e-9) and np.allclose(R_flip @ [0, 0, 1.0], [0, 0, -1.0])
    assert so3.is_rotation(da(np.array([0, 0, -5.0]), np.zeros(3)), 1e-9)


def test_tracker_stays_on_so3_and_converges():
    p = load_all()['trajectory_node']['tracker']
    tr = DifferentialTracker(p['K_wf'], p['k_Rf'], p['G_f'], p['dt_s'])
    tr.reset(np.eye(3))
    Rd = so3.expm_so3([0.0, 0.0, 1.5])
    worst = 0.0
    for _ in range(600):
        R, w, wd = tr.step(Rd, 10)
        worst = max(worst, float(np.abs(R.T @ R - np.eye(3)).max()), abs(np.linalg.det(R) - 1.0))
    assert worst < 1e-12
    assert so3.psi(R, Rd) < 1e-4 and np.linalg.norm(w) < 1e-2
    # a rotating target: Omega_f follows the target's rate
    tr.reset(np.eye(3))
    om = np.array([0.3, -0.2, 0.5])
    for k in range(1, 1001):
        R, w, _ = tr.step(so3.expm_so3(om * k * 0.01), 10)
    assert np.allclose(w, om, atol=0.05)


# ---------------------------------------------------------------- thrust and allocation
def test_thrust_to_frequency_clamps_to_band():
    f = ThrustToFrequency(19.0, 17.0, 23.0, 9.81)
    assert f([0, 0, 9.81]) == pytest.approx(19.0)
    assert f([0, 0, 0.0]) == 17.0 and f([0, 0, 100.0]) == 23.0
    assert f([0, 9.81 * 1.1, 0.0]) == pytest.approx(19.0 * 1.1)


@pytest.mark.parametrize('case,pitch,yaw,left,right', [
    ('a', 1, -1, 2, 0), ('b', 1, 0, 1, 1), ('c', 1, 1, 0, 2),
    ('d', 0, -1, 1, -1), ('e', 0, 0, 0, 0), ('f', 0, 1, -1, 1),
    ('g', -1, -1, 0, -2), ('h', -1, 0, -1, -1), ('i', -1, 1, -2, 0)])
def test_allocation_reproduces_published_table(case, pitch, yaw, left, right):
    """The X-wing's allocation from config/robot.yaml mixes pitch and yaw as the paper's table."""
    q = math.pi / 8
    a = load_allocation('default')
    lim = dict((o.name, o.limit) for o in a.outputs)['wing_bias_left']
    l, r = Allocation.biases(pitch * q, yaw * q, lim)
    assert (l, r) == (pytest.approx(left * q), pytest.approx(right * q)), case
    # the same table through the config's channels: unit gains, no limits reached
    ch = {c.name: c for c in a.channels}
    tau = [0.0, pitch * q / ch['pitch'].gain, yaw * q / ch['yaw'].gain]
    if abs(pitch * q) <= ch['pitch'].limit and abs(yaw * q) <= ch['yaw'].limit:
        out = a(tau)
        assert (out['wing_bias_left'], out['wing_bias_right']) == (pytest.approx(l), pytest.approx(r)), case


PAPER = {'attitude_node': {'gain_set': 'paper'}, 'trajectory_node': {'gain_set': 'paper'}}


def test_allocation_gains_signs_and_limits_from_config():
    a = load_allocation('default', load_all(overrides=PAPER)['attitude_node']['allocation'])   # the paper's set
    k = {c.name: c.gain for c in a.channels}
    # pitch = k_pitch tau_y: +1 here (the simulation's sign check, config/robot.yaml), authors' -1
    assert k['pitch'] in (1.0, -1.0)
    assert a.commands([0.0, 0.1, 0.0]) == (pytest.approx(0.1 * k['pitch']), 0.0, 0.0)
    assert a.commands([0.0, 10.0, 0.0])[0] == pytest.approx(0.7 * k['pitch'])    # limit 0.7
    assert a.commands([0.0, 0.0, 0.5])[1] == pytest.approx(0.15)               # yaw = 0.3 tau_z
    assert a.commands([0.0, 0.0, 5.0])[1] == pytest.approx(0.3)
    assert a.commands([0.4, 0.0, 0.0])[2] == pytest.approx(-0.2)               # roll = -0.5 tau_x
    assert a([-5.0, 0.0, 0.0])['rudder'] == pytest.approx(math.pi / 4)         # 0.8, then pi/4
    out = a([0.0, 0.7 * k['pitch'], 1.0])
    assert out['wing_bias_left'] == pytest.approx(0.7 - 0.3) and out['wing_bias_right'] == pytest.approx(math.pi / 4)


def test_gain_sets_paper_base_and_xwing_sim_default():
    """control.yaml keeps the paper's values as the base (gain set 'paper', every addition to the laws
    off); the default 'xwing_sim' keeps the PD and sliding-mode gains, the paper's axes, limits and
    roll gain, scales the pitch and yaw allocation gains down (the measured limit cycle,
    config/control.yaml) and switches additions on (docs/control_tuning.md)."""
    default = load_all()
    paper = load_all(overrides={'attitude_node': {'gain_set': 'paper'}, 'trajectory_node': {'gain_set': 'paper'}})
    assert default['attitude_node']['gain_set'] == 'xwing_sim'
    assert default['trajectory_node']['gain_set'] == 'paper'
    for k in ('k_R', 'k_Omega', 'delta_b', 'k_v', 'c', 'rho_v'):          # controller gains untouched
        assert default['attitude_node'][k] == paper['attitude_node'][k]
    pa = paper['attitude_node']
    assert (pa['phi_v'], pa['error_form']) == (0.0, 'paper')
    assert not any(pa['k_ff'] + pa['k_ffa'] + pa['ff_cutoff_hz'] + pa['lag_zero_hz'] + pa['lag_pole_hz'])
    assert (paper['attitude_node']['k_R'], paper['attitude_node']['k_Omega']) == (2.0, 0.2)
    assert default['trajectory_node'] == paper['trajectory_node']
    ap = load_allocation('default', paper['attitude_node']['allocation'])
    as_ = load_allocation('default', default['attitude_node']['allocation'])
    gp = {c.name: (c.axis, c.gain, c.limit) for c in ap.channels}
    gs = {c.name: (c.axis, c.gain, c.limit) for c in as_.channels}
    assert gp == {'pitch': (1, 1.0, 0.7), 'yaw': (2, 0.3, 0.3), 'roll': (0, -0.5, 0.8)}
    assert gs['roll'] == gp['roll'] and ap.outputs == as_.outputs
    for n in ('pitch', 'yaw'):
        assert gs[n][0] == gp[n][0] and gs[n][2] == gp[n][2] and 0 < gs[n][1] < gp[n][1]
    out = as_([0.0, 1.0, 0.0])          # +Y torque -> both biases dorsal, equal
    assert out['wing_bias_left'] == out['wing_bias_right'] == gs['pitch'][1] and out['rudder'] == 0.0
    # another robot keeps its own gains under 'xwing_sim'
    hb = load_allocation('hummingbird', default['attitude_node']['allocation'])
    assert hb.channels == load_allocation('hummingbird').channels


def test_overrides_win_over_the_gain_set_and_ros_parameters_keep_user_changes():
    """An override of a key the selected set changes is applied (not undone by the set); a node's ROS
    parameters (declared with the resolved defaults) are taken as given, and switching gain_set there
    applies the new set to the file's base while keeping the user's other changes."""
    from flap_control.params import flatten, load_node_params, unflatten, validate_node_params
    p = load_node_params('attitude_node', overrides={'allocation': {'xwing': {'yaw': {'gain': 0.2}}}})
    assert p['gain_set'] == 'xwing_sim' and p['allocation']['xwing']['yaw']['gain'] == 0.2
    assert p['allocation']['xwing']['pitch'] == load_node_params('attitude_node')['allocation']['xwing']['pitch']
    declared = flatten(load_node_params('attitude_node'))
    user = dict(declared, **{'allocation.xwing.yaw.gain': 0.2})
    assert validate_node_params('attitude_node', unflatten(user))['allocation']['xwing']['yaw']['gain'] == 0.2
    user = dict(declared, **{'gain_set': 'paper', 'k_R': 1.5})
    q = validate_node_params('attitude_node', unflatten(user))
    assert q['k_R'] == 1.5
    assert {c.name: c.gain for c in load_allocation('default', q['allocation']).channels} == \
        {'pitch': 1.0, 'yaw': 0.3, 'roll': -0.5}


def test_gain_set_errors_name_the_key_and_the_fix():
    from flap_msgs_py.config import ConfigError
    with pytest.raises(ConfigError, match=r"gain_set.*unknown gain set 'nope'.*xwing_sim"):
        load_all(overrides={'attitude_node': {'gain_set': 'nope'}})
    with pytest.raises(ConfigError, match=r"allocation.xwing.pich.*no allocation channel 'pich'.*did you mean 'pitch'"):
        load_allocation('default', {'xwing': {'pich': {'gain': 1.0}}})
