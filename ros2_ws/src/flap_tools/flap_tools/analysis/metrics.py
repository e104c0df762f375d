"""Metrics of a flight (docs/model.md section 5), on numpy arrays and on whole bags.

numpy only at import time (no matplotlib, no rclpy), so sweeps and studies can reuse `upsilon` and
`analyze_bag`. Units: time in s, angles in rad, positions in m, forces in N, torques in N m.

- `psi`: attitude error Psi(R, R_d) = 1/2 tr[G (I - R_d^T R)] (docs/model.md 4.2), one value per sample,
  computed by flap_msgs_py.so3 (the one implementation).
- `attitude_metrics` / `position_metrics`: MAX and RMS of Psi or of |e_p| = |p_d - p| over a window.
- `steady_state_window`: the automatic window after settling (rule in config/analysis.yaml).
- `upsilon`: oscillation statistic sqrt(sup_{tau1<tau2} |sum_{s=tau1}^{tau2} (f(s) - f_bar) l|), O(n).
- `saturation_fractions`: fraction of command samples at a limit.
- `cycle_average`: mean of a signal over whole stroke cycles (phase from the flapping frequency).
- `analyze_bag(path, window=None)`: all of the above from a bag, as a JSON-ready dict.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from flap_msgs_py.signals import upsilon  # noqa: F401  (re-used by the metrics below)


# ---------------------------------------------------------------- attitude and position errors
def psi(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Psi(R, R_d) per sample (docs/model.md 4.2, G = I), dimensionless in [0, 2].

    R, R_d: (3, 3) or (n, 3, 3) rotation matrices (body -> world). Returns a float or an (n,) array.
    Delegates to flap_msgs_py.so3.psi, the project's one implementation.
    """
    from flap_msgs_py import so3
    R = np.asarray(R, dtype=float)
    R_d = np.asarray(R_d, dtype=float)
    if R.ndim == 2:
        return float(so3.psi(R, R_d))
    if R.shape != R_d.shape or R.shape[1:] != (3, 3):
        raise ValueError(f'psi: R {R.shape} and R_d {R_d.shape} must both be (n, 3, 3)')
    return np.asarray(so3.psi_series(R, R_d), dtype=float)


def position_error(p: np.ndarray, p_d: np.ndarray) -> np.ndarray:
    """|e_p| = |p_d - p| per sample (m); p, p_d (n, 3)."""
    p = np.asarray(p, dtype=float)
    p_d = np.asarray(p_d, dtype=float)
    return np.linalg.norm(p_d - p, axis=-1)


def _in_window(t_s: np.ndarray, window: Sequence[float] | None) -> np.ndarray:
    t_s = np.asarray(t_s, dtype=float)
    if window is None:
        return np.ones(t_s.shape, dtype=bool)
    t0, t1 = float(window[0]), float(window[1])
    return (t_s >= t0) & (t_s <= t1)


def max_rms(values: np.ndarray, t_s: np.ndarray | None = None,
            window: Sequence[float] | None = None) -> tuple[float | None, float | None]:
    """(MAX, RMS) of the samples inside window ([t0, t1] s on t_s's axis); (None, None) when empty."""
    v = np.asarray(values, dtype=float)
    if t_s is not None:
        v = v[_in_window(t_s, window)]
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None, None
    return float(np.max(np.abs(v))), float(np.sqrt(np.mean(v * v)))


def attitude_metrics(t_s: np.ndarray, R: np.ndarray, R_d: np.ndarray,
                     window: Sequence[float] | None = None) -> dict:
    """{'psi_max', 'psi_rms'} of Psi(R, R_d) over window (s); R, R_d (n, 3, 3) at times t_s (n,)."""
    m, r = max_rms(psi(R, R_d), t_s, window)
    return {'psi_max': m, 'psi_rms': r}


def position_metrics(t_s: np.ndarray, p: np.ndarray, p_d: np.ndarray,
                     window: Sequence[float] | None = None) -> dict:
    """{'pos_err_max', 'pos_err_rms'} (m) of |p_d - p| over window (s); p, p_d (n, 3)."""
    m, r = max_rms(position_error(p, p_d), t_s, window)
    return {'pos_err_max': m, 'pos_err_rms': r}


# ---------------------------------------------------------------- steady-state window
@dataclass(frozen=True)
class Window:
    """A steady-state window [start_s, end_s] and how it was chosen (`rule`, human-readable)."""

    start_s: float
    end_s: float
    rule: str
    settle_s: float | None = None

    def as_list(self) -> list[float]:
        return [float(self.start_s), float(self.end_s)]


def moving_rms(t_s: np.ndarray, e: np.ndarray, width_s: float) -> np.ndarray:
    """RMS of e over the centred window [t - width/2, t + width/2] at every sample, O(n)."""
    t_s = np.asarray(t_s, dtype=float)
    e2 = np.asarray(e, dtype=float) ** 2
    c = np.concatenate([[0.0], np.cumsum(e2)])
    lo = np.searchsorted(t_s, t_s - width_s / 2.0, side='left')
    hi = np.searchsorted(t_s, t_s + width_s / 2.0, side='right')
    n = np.maximum(hi - lo, 1)
    return np.sqrt((c[hi] - c[lo]) / n)


def steady_state_window(t_s: np.ndarray, error: np.ndarray, span: Sequence[float] | None = None,
                        settings=None) -> Window:
    """Automatic steady-state window of an error signal (Psi or |e_p|) sampled at t_s (s).

    Over the scored span [a, b] (default: the signal's first and last time) the moving RMS of the
    error over `rms_window_s` is compared with `band_factor` x its median over the second half of the
    span; the window starts at the first t_s >= a + min_settle_s from which the moving RMS stays within
    that band for `hold_s`, at the latest at a + max_settle_fraction (b - a), and ends at b - trim_end_s.
    The settings default to config/analysis.yaml (steady_state).
    """
    from flap_tools.analysis.settings import steady_state_settings
    st = settings or steady_state_settings()
    t_s = np.asarray(t_s, dtype=float)
    e = np.abs(np.asarray(error, dtype=float))
    if t_s.size == 0:
        raise ValueError('steady_state_window: empty signal')
    a, b = (float(t_s[0]), float(t_s[-1])) if span is None else (float(span[0]), float(span[1]))
    inside = (t_s >= a) & (t_s <= b) & np.isfinite(e)
    t, e = t_s[inside], e[inside]
    end = b - st.trim_end_s
    latest = a + st.max_settle_fraction * (b - a)
    rule = (f'auto: starts when the {st.rms_window_s:g} s moving RMS of the error stays within '
            f'{st.band_factor:g}x its second-half median for {st.hold_s:g} s '
            f'(not before {st.min_settle_s:g} s, not after {st.max_settle_fraction:g} of the span), '
            f'ends {st.trim_end_s:g} s before the span end')
    if t.size < 3 or b - a <= st.min_settle_s:
        return Window(a, b, rule + ' [span too short: whole span used]', None)
    rms = moving_rms(t, e, st.rms_window_s)
    ref = float(np.median(rms[t >= a + 0.5 * (b - a)]))
    band = st.band_factor * ref
    outside = rms > band * (1 + 1e-12) + 1e-15
    # first index i with t >= a+min_settle such that no sample in [t_i, t_i + hold] is outside the band
    out_idx = np.flatnonzero(outside)
    start = None
    for i in np.flatnonzero(t >= a + st.min_settle_s):
        if t[i] > latest:
            break
        j = np.searchsorted(out_idx, i)       # next outside sample at or after i
        if j >= out_idx.size or t[out_idx[j]] > t[i] + st.hold_s:
            start = float(t[i])
            break
    if start is None:
        start = latest
        rule += ' [did not settle: latest start used]'
    return Window(start, max(start, end), rule, start)


# ---------------------------------------------------------------- saturation
def saturation_fractions(values: Mapping[str, np.ndarray], limits: Mapping[str, tuple[float, float]],
                         tolerance_fraction: float | None = None) -> dict:
    """Fraction of samples of each command at its lower or upper limit.

    values: {name: samples}; limits: {name: (low, high)} in the command's unit. A sample within
    tolerance_fraction x (high - low) of a limit counts (default from config/analysis.yaml).
    Returns {name: {'low': fraction, 'high': fraction, 'total': fraction, 'limits': [low, high]}}.
    """
    if tolerance_fraction is None:
        from flap_tools.analysis.settings import analysis_config
        tolerance_fraction = analysis_config()['saturation']['tolerance_fraction']
    out = {}
    for name, v in values.items():
        if name not in limits:
            continue
        v = np.asarray(v, dtype=float)
        v = v[np.isfinite(v)]
        lo, hi = (float(x) for x in limits[name])
        if v.size == 0 or not hi > lo:
            continue
        tol = tolerance_fraction * (hi - lo)
        f_lo = float(np.mean(v <= lo + tol))
        f_hi = float(np.mean(v >= hi - tol))
        out[name] = {'low': f_lo, 'high': f_hi, 'total': f_lo + f_hi, 'limits': [lo, hi]}
    return out


# ---------------------------------------------------------------- stroke cycles
def stroke_phase(t_s: np.ndarray, freq_t_s: np.ndarray, freq_hz: np.ndarray) -> np.ndarray:
    """Stroke phase in cycles, theta(t) / (2 pi) = integral of f dt, at times t_s (s).

    The frequency command (freq_t_s, freq_hz) is held from each sample to the next (zero-order hold),
    as the simulator applies it; before the first command the phase is 0.
    """
    ft = np.asarray(freq_t_s, dtype=float)
    fv = np.asarray(freq_hz, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if ft.size == 0:
        raise ValueError('stroke_phase: no frequency samples')
    # phase at each command time
    ph_k = np.concatenate([[0.0], np.cumsum(fv[:-1] * np.diff(ft))])
    k = np.clip(np.searchsorted(ft, t, side='right') - 1, 0, None)
    before = t < ft[0]
    ph = ph_k[k] + fv[k] * (t - ft[k])
    ph[before] = 0.0
    return ph


def cycle_average(t_s: np.ndarray, values: np.ndarray, phase_cycles: np.ndarray,
                  window: Sequence[float] | None = None) -> dict:
    """Mean of values over the whole stroke cycles inside window (s).

    values (n,) or (n, k) at t_s; phase_cycles (n,) from `stroke_phase`. Returns {'cycles': number of
    whole cycles, 'mean': (k,) mean over them, 'cycle_means': (cycles, k) per-cycle means,
    'std_of_cycle_means': (k,)}; None when no whole cycle lies in the window.
    """
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(values, dtype=float)
    v2 = v.reshape(len(t), -1)
    ph = np.asarray(phase_cycles, dtype=float)
    m = _in_window(t, window)
    if m.sum() < 2:
        return None
    c = np.floor(ph[m])
    first, last = c.min() + 1, c.max() - 1   # drop the partial cycles at both ends
    if last < first:
        return None
    keep = (c >= first) & (c <= last)
    cyc = c[keep]
    vals = v2[m][keep]
    ids = np.unique(cyc)
    means = np.array([vals[cyc == i].mean(axis=0) for i in ids])
    return {'cycles': int(ids.size), 'mean': vals.mean(axis=0), 'cycle_means': means,
            'std_of_cycle_means': means.std(axis=0)}


# ---------------------------------------------------------------- whole bags
def analyze_bag(path, window: Sequence[float] | None = None, config=None) -> dict:
    """All metrics of a bag (folder or .mcap) as a JSON-ready dict.

    Keys (None where not applicable): psi_max, psi_rms (attitude, over the window), pos_err_max,
    pos_err_rms (m), window_s ([start, end] s from the first message), window_rule, task
    ('attitude' | 'position' | 'attitude+position' | None), span_s (scored span), airborne (real
    flights: segments [start, end] s), run (run metadata: what flew), rates {topic: periodic or event
    statistics, flap_tools.analysis.rates}, saturation {joint: fractions},
    upsilon {channel: value} of /flap/aero/wrench, cycle_average {channel: mean} over whole cycles,
    duration_s, source. window: [t0, t1] s from the first message, or None for the automatic window.
    """
    from flap_tools.analysis.runlog import load_run
    from flap_tools.analysis.summary import summarize
    return summarize(load_run(path), window=window, config=config)
