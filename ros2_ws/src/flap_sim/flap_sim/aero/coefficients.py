"""Force coefficients of a flapping plate (docs/model.md section 2, "Coefficients").

Every model maps the angle of attack alpha in [0, pi] (rad) to (C_L, C_D). Past pi/2 the flow meets
the trailing edge first; a model defined on [0, pi/2] is mirrored: C_L(alpha) = -C_L(pi - alpha),
C_D(alpha) = C_D(pi - alpha) (the signed C_L then turns the lift the right way, see blade_element).

All built-in models share one harmonic form, which the compiled kernel evaluates from 8 numbers:
    C_L = l0 + l1 sin(l2 alpha + l3),  C_D = d0 - d1 cos(d2 alpha + d3)   (alpha <= pi/2, mirrored above)
A new model is a subclass of CoefficientModel giving `harmonic` (or only `coefficients` when used
with the numpy backend).
"""
from __future__ import annotations

import math

import numpy as np


class CoefficientModel:
    """Interface: `coefficients(alpha_rad) -> (C_L, C_D)`, alpha in [0, pi], arrays or scalars."""

    name = 'base'
    #: (l0, l1, l2, l3, d0, d1, d2, d3) of the harmonic form, or None if the model is not of that form.
    harmonic: tuple | None = None

    def coefficients(self, alpha):
        if self.harmonic is None:
            raise NotImplementedError
        l0, l1, l2, l3, d0, d1, d2, d3 = self.harmonic
        a = np.asarray(alpha, dtype=float)
        mirror = a > 0.5 * math.pi
        am = np.where(mirror, math.pi - a, a)
        c_l = l0 + l1 * np.sin(l2 * am + l3)
        c_l = np.where(mirror, -c_l, c_l)
        c_d = d0 - d1 * np.cos(d2 * am + d3)
        if c_l.ndim == 0:
            return float(c_l), float(c_d)
        return c_l, c_d

    def __call__(self, alpha):
        return self.coefficients(alpha)

    def __repr__(self) -> str:
        return f'{type(self).__name__}()'


class Lee2016(CoefficientModel):
    """Lee et al. 2016, Reynolds-number dependent:
    C_L = A_L sin 2alpha, C_D = C_D0 + A_D (1 - cos 2alpha),
    A_L = 1.966 - 3.94 Re^-0.429, A_D = 1.873 - 3.14 Re^-0.369, C_D0 = 0.031 + 10.48 Re^-0.764."""

    name = 'lee2016'

    def __init__(self, re: float = 7000.0):
        if not re > 0:
            raise ValueError(f'Lee2016: Reynolds number must be > 0, got {re!r}')
        self.re = float(re)
        self.A_L = 1.966 - 3.94 * re ** -0.429
        self.A_D = 1.873 - 3.14 * re ** -0.369
        self.C_D0 = 0.031 + 10.48 * re ** -0.764
        self.harmonic = (0.0, self.A_L, 2.0, 0.0, self.C_D0 + self.A_D, self.A_D, 2.0, 0.0)

    def __repr__(self) -> str:
        return f'Lee2016(re={self.re:g})'


class Dickinson1999(CoefficientModel):
    """Dickinson et al. 1999 (robofly), alpha in degrees in the paper:
    C_L = 0.225 + 1.58 sin(2.13 alpha - 7.2 deg), C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)."""

    name = 'dickinson1999'
    harmonic = (0.225, 1.58, 2.13, math.radians(-7.2), 1.92, 1.55, 2.04, math.radians(-9.82))


def rotational_coefficient(x0_hat: float) -> float:
    """Rotational-circulation coefficient C_r = pi (0.75 - x0_hat) (Kutta-Joukowski; x0_hat = pitch-axis
    chordwise position / chord)."""
    return math.pi * (0.75 - x0_hat)


def model_from_name(name: str, re: float = 7000.0) -> CoefficientModel:
    """'lee2016' -> Lee2016(re), 'dickinson1999' -> Dickinson1999()."""
    if name == 'lee2016':
        return Lee2016(re)
    if name == 'dickinson1999':
        return Dickinson1999()
    raise ValueError(f'unknown coefficient model {name!r}: use lee2016 or dickinson1999')
