"""Signal statistics shared by the analysis, the studies and the benchmarks (numpy only)."""
from __future__ import annotations

import math

import numpy as np


def upsilon(f: np.ndarray, step_s: float | None = None, t_s: np.ndarray | None = None) -> float:
    """Oscillation statistic upsilon = sqrt( sup_{tau1<tau2} | sum_{s=tau1}^{tau2} (f(s) - f_bar) l | ).

    docs/model.md section 5. f: samples of a force (N) or torque (N m) over [t0, t1] with step l = step_s
    (s); or give t_s to use each sample's own step (l_s = gap to the next sample, the last one repeats
    the previous gap) and a time-weighted mean f_bar. The sup over all sub-intervals is max minus min
    of the prefix sums S_k = sum_{s<k} (f(s) - f_bar) l_s, S_0 = 0: O(n). Units: sqrt(unit of f x s).
    """
    f = np.asarray(f, dtype=float).ravel()
    if f.size == 0:
        raise ValueError('upsilon: empty signal')
    if t_s is not None:
        t = np.asarray(t_s, dtype=float).ravel()
        if t.size != f.size:
            raise ValueError(f'upsilon: {f.size} samples but {t.size} times')
        if t.size == 1:
            return 0.0
        l = np.diff(t)
        l = np.append(l, l[-1])
    else:
        if step_s is None or not step_s > 0:
            raise ValueError('upsilon: give step_s > 0 (s) or the sample times t_s')
        l = np.full(f.size, float(step_s))
    f_bar = float(np.sum(f * l) / np.sum(l))
    s = np.concatenate([[0.0], np.cumsum((f - f_bar) * l)])
    return float(math.sqrt(max(0.0, float(np.max(s) - np.min(s)))))


# ---------------------------------------------------------------- rates
