"""Drives: crank kinematics and slew-limited servos (docs/model.md section 1), as named arrays and the
compiled functions that advance them. No MuJoCo here: the MuJoCo indices come in as arrays.

Crank: the phase integrates the flapping frequency, theta' = 2 pi f, and the frequency follows the
commanded one at most `frequency_slew_hz_s` per second (clamped to the crank's frequency range);
the stroke is phi = A sin(theta) + mean, phi' = A cos(theta) 2 pi f. Each driven joint tracks
sign * phi + offset (the second link of the X-wing is mirrored: sign -1).

Servo: the output moves towards the commanded value (clamped to its range) at most `slew_rad_s`.

The state lives in the NamedTuples below (one array element per crank, servo, crank joint or
hinge); the simulator's compiled step and its reference step both advance them with the functions
here, so the state is read straight from the arrays (e.g. `drives.cranks.phi[0]`).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np


class Slew(NamedTuple):
    """Values that follow a target at a bounded rate (max_rate <= 0: no limit, jumps to the target).
    value: current output; rate: the rate applied in the last step (units/s); low, high: the range."""
    value: np.ndarray
    max_rate: np.ndarray
    low: np.ndarray
    high: np.ndarray
    rate: np.ndarray


class Cranks(NamedTuple):
    """Stroke phi = amplitude sin(theta) + mean (rad) of each crank, its derivatives, its frequency
    (a Slew, Hz), the commanded frequency (Hz) and the PD's velocity feed-forward kv / kp (s)."""
    amplitude: np.ndarray
    mean: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    phi_ddot: np.ndarray
    freq: Slew
    command: np.ndarray
    ff: np.ndarray


class Servos(NamedTuple):
    """Output of each servo (a Slew, rad), its command, its actuator id (-1: a spring bias, no
    actuator), whether the actuator is a position servo (feed-forward ff = kv / kp on the rate) and
    the bias its hinges were last moved to (NaN: not yet)."""
    out: Slew
    command: np.ndarray
    actuator: np.ndarray
    position: np.ndarray
    ff: np.ndarray
    last_bias: np.ndarray


class CrankJoints(NamedTuple):
    """Each joint a crank drives: its crank's index, actuator id, qpos and dof addresses, sign, offset (rad)."""
    crank: np.ndarray
    actuator: np.ndarray
    qadr: np.ndarray
    vadr: np.ndarray
    sign: np.ndarray
    offset: np.ndarray


class BiasHinges(NamedTuple):
    """Each passive hinge anchored to a servo: the servo's index, bias sign, stopper half-range
    (rad), qpos address and joint id (its spring equilibrium and stoppers follow the servo)."""
    servo: np.ndarray
    sign: np.ndarray
    stop: np.ndarray
    qadr: np.ndarray
    joint: np.ndarray


class Drives(NamedTuple):
    cranks: Cranks
    servos: Servos
    joints: CrankJoints
    hinges: BiasHinges


def _f(values) -> np.ndarray:
    return np.array(list(values), dtype=float).reshape(-1)


def _i(values) -> np.ndarray:
    return np.array(list(values), dtype=np.int64).reshape(-1)


def new_slew(initial, max_rate, low, high) -> Slew:
    """Slew state at its (clamped) initial values, rate 0."""
    low, high = _f(low), _f(high)
    value = np.array([min(max(float(v), lo), hi) for v, lo, hi in zip(initial, low, high)], dtype=float).reshape(-1)
    return Slew(value, _f(max_rate), low, high, np.zeros(value.shape[0]))


def new_cranks(amplitude, mean, frequency_range, frequency_slew, initial_freq, ff) -> Cranks:
    """Cranks at phase 0 (lists, one entry per crank; frequency_range: (low, high) pairs)."""
    n = len(amplitude)
    fr = list(frequency_range)
    cr = Cranks(_f(amplitude), _f(mean), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                new_slew(initial_freq, frequency_slew, [r[0] for r in fr], [r[1] for r in fr]), np.zeros(n), _f(ff))
    for c in range(n):
        crank_update(cr, c)
    return cr


def new_servos(initial, slew, low, high, actuator, position, ff) -> Servos:
    n = len(initial)
    return Servos(new_slew(initial, slew, low, high), np.zeros(n), _i(actuator),
                  np.array(list(position), dtype=np.bool_).reshape(-1), _f(ff), np.full(n, math.nan))


def new_crank_joints(rows) -> CrankJoints:
    """rows: (crank index, actuator id, qpos address, dof address, sign, offset)."""
    cols = list(zip(*rows)) or [()] * 6
    return CrankJoints(_i(cols[0]), _i(cols[1]), _i(cols[2]), _i(cols[3]), _f(cols[4]), _f(cols[5]))


def new_bias_hinges(rows) -> BiasHinges:
    """rows: (servo index, bias sign, stop rad, qpos address, joint id)."""
    cols = list(zip(*rows)) or [()] * 5
    return BiasHinges(_i(cols[0]), _f(cols[1]), _f(cols[2]), _i(cols[3]), _i(cols[4]))


@numba.njit(cache=True)
def slew_step(s, i, target, dt):
    """Move element i of Slew s towards target (clamped to [low, high]) over dt s."""
    low = s.low[i]
    high = s.high[i]
    t = low if low > target else target          # min(max(target, low), high) as Python evaluates it
    t = high if high < t else t
    delta = t - s.value[i]
    if s.max_rate[i] > 0.0:
        lim = s.max_rate[i] * dt
        if delta > lim:
            delta = lim
        elif delta < -lim:
            delta = -lim
    s.value[i] += delta
    s.rate[i] = delta / dt


@numba.njit(cache=True)
def crank_update(cr, c):
    """phi, phi', phi'' of crank c from its phase and frequency (phi'' = -A w^2 sin(theta) +
    A cos(theta) 2 pi f', f' = the slew applied in the last step)."""
    two_pi = 2.0 * math.pi
    a = cr.amplitude[c]
    s = math.sin(cr.theta[c])
    co = math.cos(cr.theta[c])
    cr.phi[c] = a * s + cr.mean[c]
    w = two_pi * cr.freq.value[c]
    cr.phi_dot[c] = a * co * w
    cr.phi_ddot[c] = (-a) * s * w * w + a * co * 2.0 * math.pi * cr.freq.rate[c]


@numba.njit(cache=True)
def crank_step(cr, c, freq_cmd, dt):
    """Advance crank c by dt: frequency towards freq_cmd (slew-limited), then the phase."""
    slew_step(cr.freq, c, freq_cmd, dt)
    two_pi = 2.0 * math.pi
    cr.theta[c] = (cr.theta[c] + two_pi * cr.freq.value[c] * dt) % two_pi
    crank_update(cr, c)


@numba.njit(cache=True)
def apply_drives(dr, ctrl, qpos_spring, jnt_range):
    """Controls of the crank joints (PD target sign * (phi + ff phi') + offset) and the servos; a
    servo's hinges get their spring equilibrium and stoppers moved when its output moved."""
    cr = dr.cranks
    sv = dr.servos
    cj = dr.joints
    h = dr.hinges
    for k in range(cj.crank.shape[0]):
        c = cj.crank[k]
        target = cr.phi[c] + cr.ff[c] * cr.phi_dot[c]
        ctrl[cj.actuator[k]] = cj.sign[k] * target + cj.offset[k]
    out = sv.out
    for i in range(out.value.shape[0]):
        if sv.actuator[i] >= 0:
            ctrl[sv.actuator[i]] = out.value[i] + sv.ff[i] * out.rate[i] if sv.position[i] else out.value[i]
    for i in range(out.value.shape[0]):
        v = out.value[i]
        if v != sv.last_bias[i]:            # move springs and stoppers only when the bias moved
            sv.last_bias[i] = v
            for k in range(h.servo.shape[0]):
                if h.servo[k] == i:
                    b = h.sign[k] * v
                    qpos_spring[h.qadr[k]] = b
                    jnt_range[h.joint[k], 0] = b - h.stop[k]
                    jnt_range[h.joint[k], 1] = b + h.stop[k]


@numba.njit(cache=True)
def advance_drives(dr, dt):
    """Every crank and servo by dt towards its command (a servo at rest on its target stays there)."""
    cr = dr.cranks
    for c in range(cr.phi.shape[0]):
        crank_step(cr, c, cr.command[c], dt)
    out = dr.servos.out
    for s in range(out.value.shape[0]):
        target = dr.servos.command[s]
        lo = out.low[s]
        hi = out.high[s]
        t = lo if lo > target else target
        t = hi if hi < t else t
        if out.rate[s] != 0.0 or out.value[s] != t:
            slew_step(out, s, target, dt)


@numba.njit(cache=True)
def prescribed_accelerations(dr, qacc):
    """The crank joints' accelerations are the prescribed stroke's (exact, at the current time)."""
    cj = dr.joints
    for k in range(cj.crank.shape[0]):
        qacc[cj.vadr[k]] = cj.sign[k] * dr.cranks.phi_ddot[cj.crank[k]]
