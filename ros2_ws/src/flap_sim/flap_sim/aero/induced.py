"""Wing-tail interaction: actuator-disk induced velocity and the wake delay (MODEL.md section 3).

InducedFlow: u_i = -L_hat sqrt(|L| / (2 rho S_d)) from the resultant translational lift L of all
wings (world, N -> m/s). This is actuator-disk momentum theory, |u_i| = sqrt(|L| / (2 rho S_d)), as
the authors' code evaluates it (the paper's printed form carries an extra factor 1/2).

WakeDelay: a history of u_i (capacity history_capacity_s, default 1000 ms). The wake travels
caudally to the tails at the cycle-averaged induced speed, so the tails see the induced velocity
produced T_d earlier, T_d = wing_to_tail_distance / mean(|u_i| over the last flapping period); the
period is 1/f of the current flapping frequency, so the delay changes when f changes. When T_d is
longer than the history (or than the time recorded so far) or the mean speed is zero, the tails see
no induced flow. Samples are taken every dt_s (the physics step); the delayed value is linearly
interpolated between samples. All arrays may carry a leading batch dimension (B robots).
"""
from __future__ import annotations

import math

import numpy as np


class InducedFlow:
    """Actuator disk. rho_kg_m3: air density; S_d_m2: disk area (pi 0.15^2 / 2 for the authors' robot)."""

    def __init__(self, rho_kg_m3: float, S_d_m2: float):
        if not (rho_kg_m3 > 0 and S_d_m2 > 0):
            raise ValueError(f'InducedFlow: rho ({rho_kg_m3}) and S_d ({S_d_m2}) must be > 0')
        self.rho = float(rho_kg_m3)
        self.S_d = float(S_d_m2)

    @classmethod
    def from_params(cls, params) -> 'InducedFlow':
        return cls(params.rho_kg_m3, params.S_d_m2)

    def velocity(self, lift_n) -> np.ndarray:
        """u_i (m/s, world) for the resultant translational lift (N, world), shape (..., 3)."""
        L = np.asarray(lift_n, dtype=float)
        mag = np.linalg.norm(L, axis=-1, keepdims=True)
        speed = np.sqrt(mag / (2.0 * self.rho * self.S_d))
        with np.errstate(invalid='ignore', divide='ignore'):
            return np.where(mag > 0.0, -L / np.where(mag > 0.0, mag, 1.0) * speed, 0.0)


class WakeDelay:
    """History of u_i and the delayed value the tails see.

    dt_s: sample interval (the physics step, s); distance_m: wing trailing edge to tail; capacity_s:
    history length (1.0 s); batch: None for one robot (vectors (3,)) or B (vectors (B, 3)).
    Call push(u_i, freq_hz) once per step, then delayed() -> (u_delayed, delay_s).
    """

    def __init__(self, dt_s: float, distance_m: float, capacity_s: float = 1.0, batch: int | None = None):
        if not dt_s > 0:
            raise ValueError(f'WakeDelay: dt_s must be > 0, got {dt_s}')
        if distance_m < 0 or capacity_s <= 0:
            raise ValueError(f'WakeDelay: distance_m ({distance_m}) must be >= 0 and capacity_s ({capacity_s}) > 0')
        self.dt_s = float(dt_s)
        self.distance_m = float(distance_m)
        self.capacity_s = float(capacity_s)
        self.n_cap = int(round(capacity_s / dt_s)) + 1
        self.batch = batch
        shape = (self.n_cap,) + ((batch,) if batch is not None else ()) + (3,)
        self._u = np.zeros(shape)
        self._speed = np.zeros(shape[:-1])
        self._count = 0          # samples pushed so far
        self._head = -1          # index of the newest sample
        self._freq = np.full(shape[1:-1], np.nan) if batch is not None else math.nan

    @classmethod
    def from_params(cls, params, dt_s: float, batch: int | None = None) -> 'WakeDelay':
        return cls(dt_s, params.wing_to_tail_distance_m, params.history_capacity_s, batch)

    def reset(self) -> None:
        self._u[:] = 0.0
        self._speed[:] = 0.0
        self._count = 0
        self._head = -1

    def push(self, u_i, freq_hz) -> None:
        """Record the induced velocity (m/s, world; (3,) or (B, 3)) produced now, and the current
        flapping frequency (Hz; scalar or (B,)) that sets the averaging period."""
        u = np.asarray(u_i, dtype=float)
        self._head = (self._head + 1) % self.n_cap
        self._u[self._head] = u
        self._speed[self._head] = np.linalg.norm(u, axis=-1)
        self._count += 1
        self._freq = np.asarray(freq_hz, dtype=float) if self.batch is not None else float(freq_hz)

    def _ago(self, k):
        """Ring index of the sample k steps before the newest (k array or int)."""
        return (self._head - k) % self.n_cap

    def mean_speed(self) -> np.ndarray | float:
        """Mean |u_i| over the last flapping period (m/s): the samples of the last round(1/(f dt)) steps."""
        if self._count == 0:
            return 0.0 if self.batch is None else np.zeros(self.batch)
        f = np.asarray(self._freq, dtype=float)
        with np.errstate(divide='ignore', invalid='ignore'):
            n = np.where(f > 0, np.rint(1.0 / (f * self.dt_s)), 1.0)
        n = np.clip(np.nan_to_num(n, nan=1.0), 1, min(self._count, self.n_cap)).astype(int)
        if self.batch is None:
            idx = self._ago(np.arange(int(n)))
            return float(self._speed[idx].mean())
        out = np.empty(self.batch)
        for b in range(self.batch):
            out[b] = self._speed[self._ago(np.arange(n[b])), b].mean()
        return out

    def delay_s(self):
        """T_d = distance / mean(|u_i| over the last period), s (inf when the mean speed is 0)."""
        m = np.asarray(self.mean_speed(), dtype=float)
        with np.errstate(divide='ignore'):
            d = np.where(m > 0.0, self.distance_m / np.where(m > 0, m, 1.0), np.inf)
        return float(d) if self.batch is None else d

    def delayed(self):
        """(u_delayed, delay_s): the induced velocity produced delay_s before the newest sample
        (linear interpolation), or zero where delay_s exceeds the capacity or the recorded history."""
        delay = np.asarray(self.delay_s(), dtype=float)
        recorded_s = (min(self._count, self.n_cap) - 1) * self.dt_s
        ok = np.isfinite(delay) & (delay <= self.capacity_s) & (delay <= recorded_s) & (self._count > 0)
        steps = np.where(ok, delay / self.dt_s, 0.0)
        k0 = np.floor(steps).astype(int)
        frac = steps - k0
        k1 = np.minimum(k0 + 1, min(self._count, self.n_cap) - 1)
        if self.batch is None:
            if not ok:
                return np.zeros(3), float(delay)
            u = (1 - frac) * self._u[self._ago(int(k0))] + frac * self._u[self._ago(int(k1))]
            return u, float(delay)
        b = np.arange(self.batch)
        u = (1 - frac)[:, None] * self._u[self._ago(k0), b] + frac[:, None] * self._u[self._ago(k1), b]
        return np.where(ok[:, None], u, 0.0), delay
