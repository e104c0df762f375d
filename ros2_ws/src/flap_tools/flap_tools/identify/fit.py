"""What the real logs can identify, fitted cheaply against the simulator's own sensitivities.

1. Simulator sensitivities (servo_sensitivities, thrust_table): the robot held upright at rest (the
   studies' fixed-body case, flap_sim.studies.harness), fit.sensitivity_cycles wingbeats of settling,
   then the cycle-mean aerodynamic torque and force over as many: the body angular acceleration per
   unit of each servo command (B = I^-1 dtau/du, rad/s^2 per rad, central difference of
   +-fit.moment_step; I the whole robot's inertia about its com) and the thrust acceleration T/m at
   fit.thrust_frequencies x f_hover (a table, piecewise linear in f). Held, not free: over a few
   wingbeats the free body's response is dominated by its rocking and the pitch mode it excites
   (its sign flipped with the step size and the window length).
2. Rotation (fit_rotation): omega_dot (body, the central difference of the mocap rates, smoothed) =
   M u(t - tau) + D omega + c, with u the servo commands through the nominal channel map (PWM limits
   included: a saturated channel gives the value its pulse stands for). Linear least squares for
   each candidate delay per channel (fit.delays grid); then per body axis the authority scale
   g_i = (M_i . B_i) / (B_i . B_i) (real over simulated angular acceleration per command) and the
   trims u0 = -M^+ c (the commands the real robot needs for zero moment).
3. Thrust (fit_thrust): (a_z + g) / R_zz = alpha_sim(f(pwm(t - tau))) with f = f0 + (stop_us - pwm) /
   s (the motor map), least squares in (f0, s) per delay. Thrust scale and frequency map are one
   combination here (no frequency sensor in the logs): the aero scale stays 1, the map carries it.
Uncertainty: a block bootstrap (fit.block seconds, fit.bootstrap resamples) over the fit samples.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from .flightdata import FlightData, _smooth


def robot_inertia(sim) -> np.ndarray:
    """The whole robot's inertia (kg m^2) about its centre of mass, in the root's frame, now."""
    m, d = sim.model, sim.data
    root = sim.root.body
    com = d.subtree_com[root]
    I = np.zeros((3, 3))
    for b in range(1, m.nbody):
        if m.body_rootid[b] != m.body_rootid[root]:
            continue
        X = d.ximat[b].reshape(3, 3)
        r = d.xipos[b] - com
        I += X @ np.diag(m.body_inertia[b]) @ X.T + m.body_mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
    R0 = d.xmat[root].reshape(3, 3)
    return R0.T @ I @ R0


def _held_wrench(robot_path, strip_velocity: str, f_hz: float, cfg: dict, **commands) -> tuple:
    """Cycle-mean aerodynamic (force N, torque N m) on the robot held upright at rest (body frame,
    about its com: the studies' fixed-body case), after cfg sensitivity_cycles of settling, averaged
    over as many wingbeats."""
    from flap_sim.studies.core import CaseSpec
    from flap_sim.studies.harness import simulate_case
    n = cfg['sensitivity_cycles'] / f_hz
    res = simulate_case(CaseSpec(study='identify', index=0, label='sensitivity', robot=str(robot_path),
                                 strip_velocity=strip_velocity or 'strip_point', freq_hz=f_hz, settle_s=n,
                                 average_s=n, **commands))
    return res.force_N.mean(axis=0), res.torque_Nm.mean(axis=0)


SERVO_CASE_KEYS = {'wing_bias_left': 'bias_left_rad', 'wing_bias_right': 'bias_right_rad', 'rudder': 'rudder_rad'}


def servo_sensitivities(wsim, cfg: dict, f_hz: float, strip_velocity: str = '') -> dict:
    """B (3 x S): body angular acceleration per servo command (rad/s^2 per rad) at f_hz, from the
    cycle-mean torque on the held robot (central differences of +-moment_step about zero) over the
    robot's inertia; and that acceleration at zero command (the simulator's untrimmed moment)."""
    robot = wsim.robot
    sim = wsim.sim
    sim.restore(wsim.snap)
    sim.set_root_state(np.array([0.0, 0.0, 1.5]), np.eye(3), np.zeros(3), np.zeros(3))
    I_inv = np.linalg.inv(robot_inertia(sim))
    step = cfg['moment_step']
    names = [s.command for s in robot.servos if s.command in SERVO_CASE_KEYS]
    B = np.zeros((3, len(names)))
    for j, name in enumerate(names):
        up = _held_wrench(robot.source, strip_velocity, f_hz, cfg, **{SERVO_CASE_KEYS[name]: step})[1]
        dn = _held_wrench(robot.source, strip_velocity, f_hz, cfg, **{SERVO_CASE_KEYS[name]: -step})[1]
        B[:, j] = I_inv @ (up - dn) / (2 * step)
    zero = I_inv @ _held_wrench(robot.source, strip_velocity, f_hz, cfg)[1]
    return {'servo_commands': names, 'B': B, 'f_hz': f_hz, 'omega_dot_zero': zero}


def thrust_table(wsim, cfg: dict, strip_velocity: str = '') -> dict:
    """Thrust acceleration (m/s^2, cycle-mean body-z force on the held robot over its mass) at
    thrust_frequencies x f_hover, zero servo commands."""
    robot = wsim.robot
    mass = float(np.sum(wsim.sim.model.body_mass))
    fs = [r * robot.f_hover_hz for r in cfg['thrust_frequencies']]
    alphas = [float(_held_wrench(robot.source, strip_velocity, f, cfg)[0][2] / mass) for f in fs]
    return {'thrust_f_hz': fs, 'thrust_alpha_m_s2': alphas, 'alpha_curve': (np.array(fs), np.array(alphas))}


def alpha_of(curve, f):
    """Thrust acceleration (m/s^2) at frequencies f from the measured table: piecewise linear,
    extended linearly beyond its ends."""
    fs, al = curve
    f = np.asarray(f, dtype=float)
    out = np.interp(f, fs, al)
    lo, hi = f < fs[0], f > fs[-1]
    out[lo] = al[0] + (f[lo] - fs[0]) * (al[1] - al[0]) / (fs[1] - fs[0])
    out[hi] = al[-1] + (f[hi] - fs[-1]) * (al[-1] - al[-2]) / (fs[-1] - fs[-2])
    return out


def fit_samples(fds: list[FlightData], smoothing: int, fraction: float = 1.0) -> list[dict]:
    """Per flight: airborne sample times, omega, omega_dot (body), thrust acceleration along body z."""
    out = []
    for fd in fds:
        t = fd.t
        wdot = np.zeros_like(fd.omega)
        wdot[1:-1] = (fd.omega[2:] - fd.omega[:-2]) / (t[2:] - t[:-2])[:, None]
        acc = np.zeros_like(fd.v)
        acc[1:-1] = (fd.v[2:] - fd.v[:-2]) / (t[2:] - t[:-2])[:, None]
        wdot, acc = _smooth(wdot, smoothing), _smooth(acc, smoothing)
        h = 0.5 * smoothing * fd.issues['median_sample_interval_s'] * 2   # stay clear of the edges
        keep = np.zeros(len(t), dtype=bool)
        for a, b in fd.segments:
            b = a + (b - a) * fraction
            keep |= (t > a + h) & (t < b - h)
        zz = fd.R[:, 2, 2]
        out.append({'t': t[keep], 'omega': fd.omega[keep], 'omega_dot': wdot[keep],
                    'alpha': (acc[keep, 2] + 9.81) / np.clip(zz[keep], 0.5, None), 'fd': fd})
    return out


def _servo_inputs(samples, cmap, names, delays) -> np.ndarray:
    rows = []
    for s in samples:
        cols = []
        for j, name in enumerate(names):
            spec = cmap.specs[name]
            us = s['fd'].pwm_at(s['t'] - delays[j])[:, spec.channel]
            cols.append((us - spec.neutral_us) / (spec.sign * spec.us_per_unit))
        rows.append(np.column_stack(cols))
    return np.vstack(rows)


def _rot_lstsq(U, W, Wd):
    X = np.column_stack([U, W, np.ones(len(U))])
    theta, *_ = np.linalg.lstsq(X, Wd, rcond=None)
    resid = Wd - X @ theta
    return theta, resid


def fit_rotation(samples, cmap, names, B, delays_grid) -> dict:
    """Grid over per-channel delays, least squares per grid point; the best by residual."""
    W = np.vstack([s['omega'] for s in samples])
    Wd = np.vstack([s['omega_dot'] for s in samples])
    best = None
    for combo in itertools.product(delays_grid, repeat=len(names)):
        U = _servo_inputs(samples, cmap, names, combo)
        theta, resid = _rot_lstsq(U, W, Wd)
        sse = float(np.sum(resid ** 2))
        if best is None or sse < best[0]:
            best = (sse, combo, theta, U)
    sse, delays, theta, U = best
    S = len(names)
    M, D, c = theta[:S].T, theta[S:S + 3].T, theta[-1]
    r2 = 1.0 - sse / float(np.sum((Wd - Wd.mean(0)) ** 2))
    return {'delays': list(delays), 'M': M, 'D': D, 'c': c, 'r2': r2, 'U': U, 'W': W, 'Wd': Wd}


def authority_and_trim(M, c, B) -> tuple:
    """Per-axis authority scale g_i = (M_i . B_i) / (B_i . B_i) and trims u0 = -M^+ c (rad)."""
    g = np.array([float(M[i] @ B[i] / (B[i] @ B[i])) if B[i] @ B[i] > 0 else math.nan for i in range(3)])
    u0 = -np.linalg.pinv(M) @ c
    return g, u0


def fit_thrust(samples, cmap, joint, alpha_curve, delays_grid) -> dict:
    """(f0, s, delay) of f = f0 + (stop_us - pwm) / s fitted to the thrust accelerations."""
    from scipy.optimize import least_squares
    spec = cmap.specs[joint]
    A = np.concatenate([s['alpha'] for s in samples])
    stop = spec.failsafe_us
    best = None
    for tau in delays_grid:
        us = np.concatenate([s['fd'].pwm_at(s['t'] - tau)[:, spec.channel] for s in samples])
        x = stop - us

        def res(p):
            return alpha_of(alpha_curve, p[0] + x / p[1]) - A
        r = least_squares(res, [0.0, spec.us_per_unit], bounds=([-50.0, 1.0], [50.0, 1e4]))
        if best is None or r.cost < best[0]:
            best = (r.cost, tau, r, x)
    cost, tau, r, x = best
    J = r.jac
    dof = max(len(A) - 2, 1)
    s2 = 2 * cost / dof
    try:
        cov = np.linalg.inv(J.T @ J) * s2
    except np.linalg.LinAlgError:
        cov = np.full((2, 2), np.nan)
    return {'f0_hz': float(r.x[0]), 'us_per_hz': float(r.x[1]), 'delay_s': float(tau), 'cov': cov,
            'rms_m_s2': float(math.sqrt(2 * cost / len(A))), 'alpha_std_m_s2': float(np.std(A)),
            'stop_us': float(stop), 'x_us': x, 'alpha': A}


def channel_gains(M, B) -> np.ndarray:
    """Per servo channel k_j = (B_j . M_j) / (B_j . B_j): real over simulated angular acceleration per
    commanded unit, one scale per channel (the columns of M against those of B)."""
    return np.array([float(B[:, j] @ M[:, j] / (B[:, j] @ B[:, j])) for j in range(B.shape[1])])


def hover_offset(samples, cmap, joint, alpha_curve, us_per_hz: float, delay_s: float) -> float:
    """f0 (Hz) of f = f0 + (stop_us - pwm) / us_per_hz such that the simulator's mean thrust acceleration
    over the logged PWM equals the logged mean (steady hover: thrust = weight on average)."""
    from scipy.optimize import brentq
    spec = cmap.specs[joint]
    x = np.concatenate([spec.failsafe_us - s['fd'].pwm_at(s['t'] - delay_s)[:, spec.channel] for s in samples])
    target = float(np.mean(np.concatenate([s['alpha'] for s in samples])))
    fun = lambda f0: float(np.mean(alpha_of(alpha_curve, f0 + x / us_per_hz))) - target
    lo, hi = -30.0, 30.0
    grid = np.linspace(lo, hi, 121)
    vals = [fun(v) for v in grid]
    for a, b, va, vb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if va <= 0.0 <= vb:
            return float(brentq(fun, a, b))
    return float(grid[int(np.argmin(np.abs(vals)))])


def bootstrap_rotation(rot, B, t_all, block_s: float, n: int, seed: int = 0) -> dict:
    """Std of g and u0 over block-bootstrap resamples of the rotation fit (delays held)."""
    if n <= 0:
        return {}
    rng = np.random.default_rng(seed)
    blocks = np.floor((t_all - t_all.min()) / block_s).astype(int)
    ids = np.unique(blocks)
    idx_of = {b: np.nonzero(blocks == b)[0] for b in ids}
    gs, us, ks = [], [], []
    S = rot['U'].shape[1]
    for _ in range(n):
        pick = np.concatenate([idx_of[b] for b in rng.choice(ids, len(ids))])
        theta, _ = _rot_lstsq(rot['U'][pick], rot['W'][pick], rot['Wd'][pick])
        g, u0 = authority_and_trim(theta[:S].T, theta[-1], B)
        gs.append(g)
        us.append(u0)
        ks.append(channel_gains(theta[:S].T, B))
    return {'g_std': np.std(gs, axis=0), 'u0_std': np.std(us, axis=0), 'k_std': np.std(ks, axis=0)}
