"""Signal statistics for the studies: whole-cycle windows, the oscillation statistic upsilon,
Fourier fundamentals (amplitude, phase) and the dominant harmonic of a periodic signal.

All functions take uniformly sampled signals (step dt_s, seconds) and work on whole flapping cycles
of frequency freq_hz, so the mean of a periodic signal is exact.
"""
from __future__ import annotations

import math

import numpy as np

from flap_msgs_py.signals import upsilon as _upsilon


def upsilon(f, dt_s: float) -> float:
    """Oscillation statistic upsilon of docs/model.md section 5 for a signal sampled every dt_s seconds:
    the one implementation, flap_msgs_py.signals.upsilon. Units: sqrt(unit(f) * s)."""
    return float(_upsilon(np.asarray(f, dtype=float), step_s=dt_s))


def cycle_window(t_s: np.ndarray, t_end_s: float, freq_hz: float, n_cycles: int) -> np.ndarray:
    """Boolean mask of the samples in the last n_cycles whole cycles ending at t_end_s."""
    t0 = t_end_s - n_cycles / freq_hz
    return (t_s > t0 - 1e-9) & (t_s <= t_end_s + 1e-9)


def fundamental(x: np.ndarray, t_s: np.ndarray, freq_hz: float, harmonic: int = 1) -> tuple[float, float]:
    """Least-squares fit x ~ c + a cos(k w t) + b sin(k w t) over the samples; returns (amplitude, phase_rad)
    with x ~ c + amplitude * sin(k w t + phase). Use whole cycles for an unbiased fit."""
    w = 2.0 * math.pi * freq_hz * harmonic
    A = np.column_stack([np.ones_like(t_s), np.cos(w * t_s), np.sin(w * t_s)])
    coef, *_ = np.linalg.lstsq(A, np.asarray(x, dtype=float), rcond=None)
    _, a, b = coef
    return float(math.hypot(a, b)), float(math.atan2(a, b))


def wrap_pi(angle_rad: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return float(-((-angle_rad + math.pi) % (2.0 * math.pi) - math.pi))


def harmonic_spectrum(x: np.ndarray, t_s: np.ndarray, freq_hz: float, n_harmonics: int = 6) -> np.ndarray:
    """Amplitudes of harmonics 1..n_harmonics of freq_hz in x (mean removed), shape (n_harmonics,)."""
    return np.array([fundamental(x, t_s, freq_hz, k)[0] for k in range(1, n_harmonics + 1)])


def dominant_harmonic(x: np.ndarray, t_s: np.ndarray, freq_hz: float, n_harmonics: int = 6) -> int:
    """Which multiple k of freq_hz carries the largest amplitude in x (1-based)."""
    return int(np.argmax(harmonic_spectrum(x, t_s, freq_hz, n_harmonics))) + 1


def pitch_lag(stroke_rad: np.ndarray, pitch_dev_rad: np.ndarray, t_s: np.ndarray, freq_hz: float,
              sign: float | None = None) -> dict:
    """How the passive pitch deviation (pitch minus its bias) follows the stroke angle.

    Both signals are fitted with their fundamental at freq_hz (whole cycles). The sign of a pitch
    deflection relative to the stroke depends on the hinge axis (left and right wings are mirrored):
    `sign` (+1 or -1) makes s * pitch > 0 mean "trailing edge (wing com) displaced towards +stroke";
    the simulator harness computes it from the model's geometry (harness.pitch_signs). Without it,
    s is taken from the data (s * pitch within 90 deg of the stroke). The lag is the phase by which
    s * pitch trails the stroke angle (> 0: the pitch peaks after the stroke does), in (-180, 180].
    Two limits bracket a passive wing: 0 deg, a deflection in phase with the stroke angle (the wing's
    inertia against the stroke acceleration), and 90 deg, opposite to the stroke velocity (the
    quasi-steady aerodynamic load turns the trailing edge back; the wing flips exactly at stroke
    reversal).

    Returns amplitude_rad (half peak-to-peak of the deviation), fundamental_rad (its fundamental's
    amplitude), stroke_amplitude_rad, lag_rad, lag_s (lag as time), sign.
    """
    amp_s, ph_s = fundamental(stroke_rad, t_s, freq_hz)
    amp_p, ph_p = fundamental(pitch_dev_rad, t_s, freq_hz)
    d = wrap_pi(ph_p - ph_s)
    if sign is None:
        sign = 1.0
        if abs(d) > math.pi / 2.0:
            sign = -1.0
            d = wrap_pi(d + math.pi)
    elif sign < 0:
        d = wrap_pi(d + math.pi)
    lag = -d
    return {
        'amplitude_rad': float(0.5 * (np.max(pitch_dev_rad) - np.min(pitch_dev_rad))),
        'fundamental_rad': amp_p,
        'stroke_amplitude_rad': amp_s,
        'lag_rad': lag,
        'lag_s': lag / (2.0 * math.pi * freq_hz),
        'sign': float(sign),
    }
