"""Angular-velocity filter of docs/model.md section 4.1.

Second-order low-pass per axis, H(s) = w_n^2 / (s^2 + 2 zeta w_n s + w_n^2) (w_n rad/s, zeta 1),
discretised EXACTLY for a zero-order-held input over each step: with state x = (y, y'),
x' = A x + B u, the step over dt_s is x_{k+1} = x_ss + e^{A dt} (x_k - x_ss), x_ss = (u_k, 0).
dt_s comes from the message stamps, so irregular sampling is handled; e^{A dt} is computed in closed
form (under-, critically or over-damped) and cached for the last dt. Input and output are body-frame
angular rates in rad/s. Scalar math: three axes of a 2-state filter are cheaper in plain floats than
in tiny numpy arrays.

Optional notches (notch_hz, notch_q; none by default, the paper's filter): each
N(s) = (s^2 + w_0^2) / (s^2 + (w_0/Q) s + w_0^2) = 1 - (2 zeta_0 / w_0) s L(s), with L the second-order
low-pass above at w_0 and zeta_0 = 1/(2Q): so a notch is the same exactly discretised 2-state stage,
its output u - (2 zeta_0 / w_0) y'. They run after the low-pass, in the order given.
"""
from __future__ import annotations

import math


def transition(w_n: float, zeta: float, dt_s: float) -> tuple[float, float, float, float]:
    """e^{A dt} of A = [[0, 1], [-w_n^2, -2 zeta w_n]] as (p11, p12, p21, p22)."""
    s = zeta * w_n
    e = math.exp(-s * dt_s)
    if zeta < 1.0 - 1e-9:
        wd = w_n * math.sqrt(1.0 - zeta * zeta)
        c, sn = math.cos(wd * dt_s), math.sin(wd * dt_s)
        return (e * (c + s / wd * sn), e * sn / wd, -e * w_n * w_n / wd * sn, e * (c - s / wd * sn))
    if zeta > 1.0 + 1e-9:
        wd = w_n * math.sqrt(zeta * zeta - 1.0)
        c, sn = math.cosh(wd * dt_s), math.sinh(wd * dt_s)
        return (e * (c + s / wd * sn), e * sn / wd, -e * w_n * w_n / wd * sn, e * (c - s / wd * sn))
    t = dt_s  # critically damped
    return (e * (1.0 + w_n * t), e * t, -e * w_n * w_n * t, e * (1.0 - w_n * t))


def cutoff_3db_hz(w_n: float, zeta: float) -> float:
    """Frequency (Hz) where |H(j w)| = 1/sqrt(2): w/w_n = sqrt(1 - 2 zeta^2 + sqrt((1 - 2 zeta^2)^2 + 1))."""
    a = 1.0 - 2.0 * zeta * zeta
    return w_n * math.sqrt(a + math.sqrt(a * a + 1.0)) / (2.0 * math.pi)


class RateFilter:
    """Three independent second-order low-pass filters for (wx, wy, wz) in rad/s.

    update(t_ns, wx, wy, wz) -> (yx, yy, yz). The first sample initialises the output to the input
    (no start transient); a non-increasing stamp leaves the state unchanged; a gap longer than
    max_gap_s restarts the filter at the input (stale history is not worth filtering).
    """

    __slots__ = ('w_n', 'zeta', 'max_gap_s', '_t_ns', '_y', '_yd', '_dt_ns', '_phi', 'notches', '_out')

    def __init__(self, w_n: float, zeta: float, max_gap_s: float = 0.1, notch_hz=(), notch_q: float = 2.0):
        if not (w_n > 0.0 and zeta > 0.0):
            raise ValueError(f'rate filter needs w_n > 0 and zeta > 0, got w_n={w_n}, zeta={zeta}')
        if any(not f > 0.0 for f in notch_hz) or not notch_q > 0.0:
            raise ValueError(f'rate filter notches need frequencies > 0 and Q > 0, got {list(notch_hz)}, Q={notch_q}')
        self.w_n, self.zeta, self.max_gap_s = float(w_n), float(zeta), float(max_gap_s)
        self.notches = [_Notch(2.0 * math.pi * float(f), 0.5 / float(notch_q)) for f in notch_hz]
        self.reset()

    def reset(self) -> None:
        self._t_ns = None
        self._y = [0.0, 0.0, 0.0]
        self._yd = [0.0, 0.0, 0.0]
        self._dt_ns = -1
        self._phi = (1.0, 0.0, 0.0, 1.0)
        self._out = None
        for n in self.notches:
            n.reset()

    def update(self, t_ns: int, wx: float, wy: float, wz: float) -> tuple[float, float, float]:
        u = (wx, wy, wz)
        if self._t_ns is None or (t_ns - self._t_ns) * 1e-9 > self.max_gap_s:
            self._t_ns = t_ns
            self._y = [float(wx), float(wy), float(wz)]
            self._yd = [0.0, 0.0, 0.0]
            for n in self.notches:
                n.start(self._y)
            return wx, wy, wz
        dt_ns = t_ns - self._t_ns
        if dt_ns <= 0:
            return self._y[0], self._y[1], self._y[2]
        self._t_ns = t_ns
        if dt_ns != self._dt_ns:
            self._dt_ns = dt_ns
            self._phi = transition(self.w_n, self.zeta, dt_ns * 1e-9)
        p11, p12, p21, p22 = self._phi
        y, yd = self._y, self._yd
        for i in range(3):
            e = y[i] - u[i]
            d = yd[i]
            y[i] = u[i] + p11 * e + p12 * d
            yd[i] = p21 * e + p22 * d
        if not self.notches:
            return y[0], y[1], y[2]
        v = list(y)
        for n in self.notches:
            v = n.update(dt_ns, v)
        self._out = v
        return v[0], v[1], v[2]

    @property
    def output(self) -> tuple[float, float, float]:
        return tuple(self._out) if self.notches and self._out is not None else tuple(self._y)


class _Notch:
    """One notch stage (three axes): output u - (2 zeta / w_0) y' of a low-pass at w_0, zeta."""

    __slots__ = ('w0', 'zeta', 'gain', '_y', '_yd', '_dt_ns', '_phi')

    def __init__(self, w0: float, zeta: float):
        self.w0, self.zeta, self.gain = w0, zeta, 2.0 * zeta / w0
        self.reset()

    def reset(self) -> None:
        self._y = [0.0, 0.0, 0.0]
        self._yd = [0.0, 0.0, 0.0]
        self._dt_ns = -1
        self._phi = (1.0, 0.0, 0.0, 1.0)

    def start(self, u) -> None:
        self._y = [float(x) for x in u]
        self._yd = [0.0, 0.0, 0.0]

    def update(self, dt_ns: int, u) -> list:
        if dt_ns != self._dt_ns:
            self._dt_ns = dt_ns
            self._phi = transition(self.w0, self.zeta, dt_ns * 1e-9)
        p11, p12, p21, p22 = self._phi
        y, yd, out = self._y, self._yd, [0.0, 0.0, 0.0]
        for i in range(3):
            e = y[i] - u[i]
            d = yd[i]
            y[i] = u[i] + p11 * e + p12 * d
            yd[i] = p21 * e + p22 * d
            out[i] = u[i] - self.gain * yd[i]
        return out
