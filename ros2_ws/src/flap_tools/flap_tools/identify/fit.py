"""What the real logs can identify, fitted cheaply against the simulator's own sensitivities.

1. Simulator sensitivities (sim_sensitivities): from the periodic flapping snapshot, upright and at
   rest (plus the rocking of the snapshot's phase), a few whole wingbeats with one command changed:
   the change of the wingbeat-mean body rate and velocity from the first wingbeat to the last over
   the time between them, i.e. the cycle-mean body angular acceleration per
   unit of each servo command (B, rad/s^2 per rad, central difference of +-fit.moment_step) and the
   cycle-mean thrust acceleration T/m along body z at fit.thrust_frequencies x f_hover (a parabola in f).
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


def sim_sensitivities(wsim, cfg: dict) -> dict:
    """B (3 x S) body angular acceleration per servo command, alpha(f) thrust acceleration polynomial."""
    robot, sim = wsim.robot, wsim.sim
    f_h = robot.f_hover_hz
    cycles = cfg['sensitivity_cycles']
    base = {c.command: f_h for c in robot.cranks}
    base.update({s.command: 0.0 for s in robot.servos})

    def response(cmds: dict, f: float) -> tuple:
        # wingbeat means of the body rate and velocity around the first and the last of `cycles`
        # wingbeats: their difference over the time between them is the cycle-mean acceleration
        half = int(round(0.5 / f / sim.dt_s))
        h1, h2 = half, int(round(cycles / f / sim.dt_s)) - half
        out = wsim.run((np.zeros(3) + [0.0, 0.0, 1.5], np.eye(3), np.zeros(3), np.zeros(3)), lambda k: cmds,
                       [h1, h2], half)
        T = (h2 - h1) * sim.dt_s
        zz = max(sim.true_state().R[2, 2], 0.5)
        return (out[1][2] - out[0][2]) / T, ((wsim.v_mean[1][2] - wsim.v_mean[0][2]) / T - sim.gravity[2]) / zz
    step = cfg['moment_step']
    names = [s.command for s in robot.servos]
    B = np.zeros((3, len(names)))
    for j, name in enumerate(names):
        up = response(dict(base, **{name: step}), f_h)[0]
        dn = response(dict(base, **{name: -step}), f_h)[0]
        B[:, j] = (up - dn) / (2 * step)
    fs = [r * f_h for r in cfg['thrust_frequencies']]
    alphas = []
    for f in fs:
        alphas.append(response(dict(base, **{c.command: f for c in robot.cranks}), f)[1])
    poly = np.polyfit(fs, alphas, 2)
    return {'servo_commands': names, 'B': B, 'thrust_f_hz': fs, 'thrust_alpha_m_s2': alphas, 'alpha_poly': poly,
            'omega_dot_zero': response(base, f_h)[0]}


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


def fit_thrust(samples, cmap, joint, alpha_poly, delays_grid) -> dict:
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
            return np.polyval(alpha_poly, p[0] + x / p[1]) - A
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


def hover_offset(samples, cmap, joint, alpha_poly, us_per_hz: float, delay_s: float) -> float:
    """f0 (Hz) of f = f0 + (stop_us - pwm) / us_per_hz such that the simulator's mean thrust acceleration
    over the logged PWM equals the logged mean (steady hover: thrust = weight on average)."""
    from scipy.optimize import brentq
    spec = cmap.specs[joint]
    x = np.concatenate([spec.failsafe_us - s['fd'].pwm_at(s['t'] - delay_s)[:, spec.channel] for s in samples])
    target = float(np.mean(np.concatenate([s['alpha'] for s in samples])))
    fun = lambda f0: float(np.mean(np.polyval(alpha_poly, f0 + x / us_per_hz))) - target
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
