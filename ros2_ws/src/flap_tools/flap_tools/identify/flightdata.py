"""A real flight log as the sim-to-real code uses it: distinct mocap samples, states, commands, segments.

The authors' logs (flap_tools.flight_import.load_flight_mat) hold one row per controller cycle; the
mocap pose repeats between its distinct samples (about 50 Hz). Here:
- rows whose pose or PWM is not finite are dropped, and so are rows whose R is not a rotation
  (max(|det R - 1|, |R^T R - I|_F) > import.rotation_tolerance of config/analysis.yaml, the tolerance
  `flap import` uses; the others are projected to SO(3)); both counted;
- a pose equal to the previous row's is a repeat: only its first row (stamp) is kept;
- body rates: omega_k = log(R_{k-1}^T R_{k+1}) / (t_{k+1} - t_{k-1}) (body frame) on the distinct samples,
  then a centred moving average of data.rate_smoothing_samples; velocity: the same central difference
  and smoothing of the positions (world);
- segments: airborne (flight_import.airborne_segments, config/analysis.yaml airborne), split wherever two
  distinct samples are more than data.max_gap_s apart;
- commands: the PWM row in force at a time (zero-order hold on the rows' stamps), through a channel map.
Times are seconds from the log's first row. Problems are counted in `issues`, never raised, unless
nothing usable is left (FlightLogError, one line).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from flap_tools.flight_import import FlightLogError, airborne_segments, load_flight_mat, motor_running


@dataclass
class FlightData:
    """Distinct samples t (n,), p (n,3) m, R (n,3,3), v (n,3) m/s world, omega (n,3) rad/s body; the
    command rows t_cmd (m,), pwm (m,4) us; airborne segments [[t0, t1]] s; issues {name: count/list}."""
    source: str
    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    t_cmd: np.ndarray
    pwm: np.ndarray
    segments: list
    issues: dict = field(default_factory=dict)

    def pwm_at(self, t) -> np.ndarray:
        """PWM rows (us) in force at times t (zero-order hold; before the first row: the first)."""
        i = np.searchsorted(self.t_cmd, np.asarray(t, dtype=float), side='right') - 1
        return self.pwm[np.clip(i, 0, len(self.t_cmd) - 1)]

    def state_at(self, t: float) -> tuple:
        """(p, R, v, omega) interpolated at t (linear; R by slerp)."""
        i = int(np.clip(np.searchsorted(self.t, t, side='right') - 1, 0, len(self.t) - 2))
        a = (t - self.t[i]) / (self.t[i + 1] - self.t[i])
        lerp = lambda x: x[i] + a * (x[i + 1] - x[i])
        slerp = Slerp([0.0, 1.0], Rotation.from_matrix(self.R[i:i + 2]))
        return lerp(self.p), slerp([a]).as_matrix()[0], lerp(self.v), lerp(self.omega)

    def slice(self, t0: float, t1: float) -> 'FlightData':
        """The same flight cut to [t0, t1] (s), segments clipped."""
        k = (self.t >= t0) & (self.t <= t1)
        c = (self.t_cmd >= t0) & (self.t_cmd <= t1)
        segs = [[max(a, t0), min(b, t1)] for a, b in self.segments if b > t0 and a < t1]
        return FlightData(self.source, self.t[k], self.p[k], self.R[k], self.v[k], self.omega[k], self.t_cmd[c],
                          self.pwm[c], segs, dict(self.issues))

    @property
    def airborne_s(self) -> float:
        return float(sum(b - a for a, b in self.segments))


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average of n samples along axis 0 (edges: the shorter window that fits)."""
    if n <= 1 or len(x) < 2:
        return x
    h = n // 2
    c = np.cumsum(np.vstack([np.zeros((1,) + x.shape[1:]), x]), axis=0)
    idx = np.arange(len(x))
    lo, hi = np.clip(idx - h, 0, len(x)), np.clip(idx + h + 1, 0, len(x))
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


def body_rates(t: np.ndarray, R: np.ndarray, smoothing: int) -> np.ndarray:
    """Body rates (rad/s) from rotations at times t: SO(3) central difference, then a moving average."""
    n = len(t)
    w = np.zeros((n, 3))
    if n < 3:
        return w
    rel = Rotation.from_matrix(np.einsum('kji,kjl->kil', R[:-2], R[2:]))      # R_{k-1}^T R_{k+1}
    w[1:-1] = rel.as_rotvec() / (t[2:] - t[:-2])[:, None]
    w[0], w[-1] = w[1], w[-2]
    return _smooth(w, smoothing)


def velocities(t: np.ndarray, p: np.ndarray, smoothing: int) -> np.ndarray:
    """World velocities (m/s): central difference of the positions, then a moving average."""
    v = np.zeros_like(p)
    if len(t) >= 3:
        v[1:-1] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
        v[0], v[-1] = v[1], v[-2]
    return _smooth(v, smoothing)


def _rotation_deviation(R: np.ndarray) -> np.ndarray:
    eye = np.eye(3)
    orth = np.linalg.norm(np.einsum('kji,kjl->kil', R, R) - eye, axis=(1, 2))
    return np.maximum(np.abs(np.linalg.det(R) - 1.0), orth)


def load_flight(path, settings: dict | None = None, analysis=None, cmap=None) -> FlightData:
    """Read and clean one flight log (module docstring). settings: config/identify.yaml's section."""
    from flap_tools.analysis.settings import analysis_config
    from flap_tools.flight_import import channel_map
    from .settings import identify_config
    s = (settings or identify_config())['data']
    cfg = analysis_config(analysis)
    raw = load_flight_mat(path)
    t_all = raw['t_s'] - raw['t_s'][0]
    n_all = t_all.size
    p, R, pwm = raw['p'], raw['R'], raw['pwm_us']
    finite = np.isfinite(p).all(1) & np.isfinite(R).reshape(n_all, 9).all(1) & np.isfinite(pwm).all(1)
    dev = np.full(n_all, np.inf)
    dev[finite] = _rotation_deviation(R[finite])
    rot_ok = dev <= cfg['import']['rotation_tolerance']
    good = finite & rot_ok
    issues = {'rows': int(n_all), 'non_finite_rows': int(np.sum(~finite)),
              'non_rotation_rows': int(np.sum(finite & ~rot_ok))}
    if np.sum(good) < 3:
        raise FlightLogError(f'{path}: only {int(np.sum(good))} of {n_all} rows have a finite pose, PWM and a '
                             f'rotation R: nothing to predict or fit. Fix: give a flight log with mocap samples')
    tg, pg, Rg, pwg = t_all[good], p[good], R[good], pwm[good]
    same = np.r_[False, np.all(pg[1:] == pg[:-1], axis=1) & np.all(Rg[1:] == Rg[:-1], axis=(1, 2))]
    distinct = ~same
    # a repeated stamp with a new pose is a new sample logged late: keep the later rows apart in time
    td, pd_, Rd = tg[distinct], pg[distinct], Rg[distinct]
    keep = np.r_[True, np.diff(td) > 0]
    td, pd_, Rd = td[keep], pd_[keep], Rd[keep]
    issues['repeated_rows'] = int(np.sum(same))
    issues['distinct_samples'] = int(td.size)
    if td.size < 3:
        raise FlightLogError(f'{path}: {td.size} distinct mocap samples: too few to differentiate. '
                             f'Fix: give a flight log with a moving pose')
    gaps = np.diff(td)
    big = np.nonzero(gaps > s['max_gap_s'])[0]
    issues['gaps'] = [[round(float(td[i]), 3), round(float(gaps[i]), 3)] for i in big]
    issues['median_sample_interval_s'] = float(np.median(gaps))
    issues['rate_smoothing_samples'] = int(s['rate_smoothing_samples'])
    Rd = Rotation.from_matrix(Rd).as_matrix()          # exact rotations for the differences
    omega = body_rates(td, Rd, s['rate_smoothing_samples'])
    vel = velocities(td, pd_, s['rate_smoothing_samples'])
    cmap = cmap or channel_map()
    on = motor_running(cmap, pwg, cfg['airborne']['motor_stop_margin_us'])
    segs = airborne_segments(tg, pg[:, 2], on, cfg['airborne'])
    split = []
    for a, b in segs:
        cuts = [a] + [x for i in big for x in (float(td[i]), float(td[i + 1])) if a < td[i] < b] + [b]
        split += [[cuts[k], cuts[k + 1]] for k in range(0, len(cuts) - 1, 2) if cuts[k + 1] > cuts[k]]
    issues['airborne_segments_s'] = [[round(a, 3), round(b, 3)] for a, b in split]
    # commands: one row per stamp (the last row logged at it)
    last = np.r_[np.diff(tg) > 0, True]
    return FlightData(str(Path(path)), td, pd_, Rd, vel, omega, tg[last], pwg[last], split, issues)


def issues_line(fd: FlightData) -> str:
    """One line naming what was dropped or split."""
    i = fd.issues
    return (f"{Path(fd.source).name}: {i['rows']} rows, {i['distinct_samples']} distinct mocap samples "
            f"(median {i['median_sample_interval_s'] * 1e3:.1f} ms), dropped {i['non_finite_rows']} non-finite and "
            f"{i['non_rotation_rows']} non-rotation rows, {len(i['gaps'])} gaps, airborne {fd.airborne_s:.1f} s "
            f"in {len(fd.segments)} segments")
