"""Wind: a constant free flow plus an optional gust model (world frame ENU, m/s).

Gust models (scenario `wind.gust.type`):
- none
- one_minus_cos: discrete gust u(t) = amplitude (1 - cos(2 pi (t - start)/duration)) / 2 for
  start <= t <= start + duration, else 0 (the standard discrete-gust shape).
- sine: u(t) = amplitude sin(2 pi frequency t).
- gauss_markov: turbulence as a first-order Gauss-Markov process per axis, exact discretisation
  x_{k+1} = e^{-dt/tau} x_k + sigma sqrt(1 - e^{-2 dt/tau}) n_k, n_k ~ N(0, 1), from a seeded RNG.
"""
from __future__ import annotations

import math

import numpy as np

from flap_msgs_py.config import Field

GUST_TYPES = ('none', 'one_minus_cos', 'sine', 'gauss_markov')
WIND_SCHEMA = {
    'constant': Field(list, length=3, item=Field(float, unit='m/s'), default=[0.0, 0.0, 0.0]),
    'gust': {
        'type': Field(str, choices=GUST_TYPES, default='none'),
        'amplitude': Field(list, length=3, item=Field(float, unit='m/s'), default=[0.0, 0.0, 0.0]),
        'start': Field(float, unit='s', range=(0.0, None), default=0.0),
        'duration': Field(float, unit='s', range=(0.0, None), default=0.0),
        'frequency': Field(float, unit='Hz', range=(0.0, None), default=0.0),
        'sigma': Field(list, length=3, item=Field(float, unit='m/s', range=(0.0, None)), default=[0.0, 0.0, 0.0]),
        'tau': Field(float, unit='s', range=(1e-6, None), default=1.0),
    },
}


class WindModel:
    """wind(t_s) -> (3,) m/s world. cfg: a dict checked against WIND_SCHEMA; rng: numpy Generator
    (gauss_markov only); dt_s: the step at which wind() is called (gauss_markov advances one step
    per call). `steady` is True when the wind never changes (the simulator then skips it)."""

    def __init__(self, cfg: dict, rng: np.random.Generator, dt_s: float):
        self.constant = np.asarray(cfg['constant'], dtype=float)
        g = cfg['gust']
        self.kind = g['type']
        self.amplitude = np.asarray(g['amplitude'], dtype=float)
        self.start, self.duration, self.frequency = g['start'], g['duration'], g['frequency']
        self.sigma = np.asarray(g['sigma'], dtype=float)
        self.tau = g['tau']
        self.rng = rng
        self.dt_s = dt_s
        self._x = np.zeros(3)
        self._a = math.exp(-dt_s / self.tau)
        self._b = math.sqrt(1.0 - self._a * self._a)
        self._out = self.constant.copy()
        self.steady = self.kind == 'none'

    def wind(self, t_s: float) -> np.ndarray:
        """Wind at t_s (world, m/s). Returns an internal array: copy it to keep it."""
        if self.kind == 'none':
            return self.constant
        if self.kind == 'one_minus_cos':
            if self.duration > 0 and self.start <= t_s <= self.start + self.duration:
                s = 0.5 * (1.0 - math.cos(2.0 * math.pi * (t_s - self.start) / self.duration))
                np.multiply(self.amplitude, s, out=self._out)
                self._out += self.constant
            else:
                self._out[:] = self.constant
        elif self.kind == 'sine':
            np.multiply(self.amplitude, math.sin(2.0 * math.pi * self.frequency * t_s), out=self._out)
            self._out += self.constant
        else:
            self._x = self._a * self._x + self._b * self.sigma * self.rng.standard_normal(3)
            np.add(self.constant, self._x, out=self._out)
        return self._out
