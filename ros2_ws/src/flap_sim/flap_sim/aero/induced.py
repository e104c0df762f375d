"""Wing-tail interaction: actuator-disk induced velocity and the wake delay (docs/model.md section 3).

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
        self._k = 1.0 / (2.0 * self.rho * self.S_d)

    @classmethod
    def from_params(cls, params) -> 'InducedFlow':
        return cls(params.rho_kg_m3, params.S_d_m2)

    def velocity(self, lift_n) -> np.ndarray:
        """u_i (m/s, world) for the resultant translational lift (N, world), shape (..., 3)."""
        L = np.asarray(lift_n, dtype=float)
        if L.shape == (3,):                       # one robot: scalar arithmetic (per-step path)
            x, y, z = float(L[0]), float(L[1]), float(L[2])
            mag = math.sqrt(x * x + y * y + z * z)
            if mag == 0.0:
                return np.zeros(3)
            f = -math.sqrt(mag * self._k) / mag
            return np.array([f * x, f * y, f * z])
        mag = np.linalg.norm(L, axis=-1, keepdims=True)
        safe = np.where(mag > 0.0, mag, 1.0)
        return -L / safe * np.sqrt(mag * self._k)


class WakeDelay:
    """History of u_i and the delayed value the tails see.

    dt_s: sample interval (the physics step, s); distance_m: wing trailing edge to tail; capacity_s:
    history length (1.0 s); batch: None for one robot (vectors (3,)) or B (vectors (B, 3)).
    Call push(u_i, freq_hz) once per step, then delayed() -> (u_delayed, delay_s).
    The cycle mean uses running sums of |u_i| (constant time per step).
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
        lead = (batch,) if batch is not None else ()
        self._u = np.zeros((self.n_cap,) + lead + (3,))
        self._csum = np.zeros((self.n_cap,) + lead)   # running sum of |u_i| up to and including each sample
        self._count = 0          # samples pushed so far
        self._head = -1          # index of the newest sample
        self._total = 0.0 if batch is None else np.zeros(batch)
        self._freq = math.nan if batch is None else np.full(batch, np.nan)

    @classmethod
    def from_params(cls, params, dt_s: float, batch: int | None = None) -> 'WakeDelay':
        return cls(dt_s, params.wing_to_tail_distance_m, params.history_capacity_s, batch)

    def reset(self) -> None:
        self._u[:] = 0.0
        self._csum[:] = 0.0
        self._count = 0
        self._head = -1
        self._total = 0.0 if self.batch is None else np.zeros(self.batch)

    def push(self, u_i, freq_hz) -> None:
        """Record the induced velocity (m/s, world; (3,) or (B, 3)) produced now, and the current
        flapping frequency (Hz; scalar or (B,)) that sets the averaging period."""
        h = (self._head + 1) % self.n_cap
        self._head = h
        if self.batch is None:
            u = self._u[h]
            u[:] = u_i
            x, y, z = float(u[0]), float(u[1]), float(u[2])
            self._total += math.sqrt(x * x + y * y + z * z)
            self._csum[h] = self._total
            self._freq = float(freq_hz)
        else:
            self._u[h] = u_i
            self._total = self._total + np.linalg.norm(self._u[h], axis=-1)
            self._csum[h] = self._total
            self._freq = np.broadcast_to(np.asarray(freq_hz, dtype=float), (self.batch,)).copy()
        self._count += 1

    def _period_samples(self, f):
        """Samples in the current flapping period, within what the history holds (>= 1; at most
        n_cap - 1 once the ring is full, so the running sum before the window is still stored)."""
        held = min(self._count, self.n_cap - 1)
        if self.batch is None:
            n = round(1.0 / (f * self.dt_s)) if f > 0 and math.isfinite(f) else 1
            return max(1, min(int(n), held))
        with np.errstate(divide='ignore', invalid='ignore'):
            n = np.where((f > 0) & np.isfinite(f), np.rint(1.0 / (f * self.dt_s)), 1.0)
        return np.clip(np.nan_to_num(n, nan=1.0), 1, held).astype(int)

    def mean_speed(self):
        """Mean |u_i| over the last flapping period (m/s): the samples of the last round(1/(f dt)) steps."""
        if self._count == 0:
            return 0.0 if self.batch is None else np.zeros(self.batch)
        n = self._period_samples(self._freq)
        h = self._head
        if self.batch is None:
            before = self._csum[(h - n) % self.n_cap] if n < self._count else 0.0
            return (self._total - float(before)) / n
        idx = (h - n) % self.n_cap
        before = np.where(n < self._count, self._csum[idx, np.arange(self.batch)], 0.0)
        return (self._total - before) / n

    def delay_s(self):
        """T_d = distance / mean(|u_i| over the last period), s (inf when the mean speed is 0)."""
        m = self.mean_speed()
        if self.batch is None:
            return self.distance_m / m if m > 0.0 else math.inf
        safe = np.where(m > 0.0, m, 1.0)
        return np.where(m > 0.0, self.distance_m / safe, np.inf)

    def delayed(self):
        """(u_delayed, delay_s): the induced velocity produced delay_s before the newest sample
        (linear interpolation), or zero where delay_s exceeds the capacity or the recorded history."""
        delay = self.delay_s()
        held = min(self._count, self.n_cap)
        recorded_s = (held - 1) * self.dt_s
        h, cap = self._head, self.n_cap
        if self.batch is None:
            if not (self._count > 0 and delay <= self.capacity_s and delay <= recorded_s):
                return np.zeros(3), delay
            steps = delay / self.dt_s
            k0 = int(steps)
            frac = steps - k0
            k1 = min(k0 + 1, held - 1)
            return (1.0 - frac) * self._u[(h - k0) % cap] + frac * self._u[(h - k1) % cap], delay
        ok = np.isfinite(delay) & (delay <= self.capacity_s) & (delay <= recorded_s) & (self._count > 0)
        steps = np.where(ok, delay / self.dt_s, 0.0)
        k0 = np.floor(steps).astype(int)
        frac = steps - k0
        k1 = np.minimum(k0 + 1, held - 1)
        b = np.arange(self.batch)
        u = (1 - frac)[:, None] * self._u[(h - k0) % cap, b] + frac[:, None] * self._u[(h - k1) % cap, b]
        return np.where(ok[:, None], u, 0.0), delay
