"""Measured event rates (mocap frames, commands, TX frames) over a sliding window, and gap statistics."""
from __future__ import annotations

import collections
import threading


class RateMeter:
    """Counts events at monotonic times (s); rate_hz(now) over the last window_s, max gap since reset."""

    def __init__(self, window_s: float = 1.0):
        self.window_s = float(window_s)
        self._times: collections.deque[float] = collections.deque()
        self._lock = threading.Lock()
        self.count = 0
        self.last_s: float | None = None
        self.max_gap_s = 0.0

    def tick(self, t_s: float) -> None:
        with self._lock:
            if self.last_s is not None:
                self.max_gap_s = max(self.max_gap_s, t_s - self.last_s)
            self.last_s = t_s
            self.count += 1
            self._times.append(t_s)
            self._trim(t_s)

    def rate_hz(self, now_s: float) -> float:
        with self._lock:
            self._trim(now_s)
            n = len(self._times)
            if n < 2:
                return 0.0
            span = max(now_s - self._times[0], self._times[-1] - self._times[0])
            return (n - 1) / span if span > 0 else 0.0

    def _trim(self, now_s: float) -> None:
        while self._times and now_s - self._times[0] > self.window_s:
            self._times.popleft()
