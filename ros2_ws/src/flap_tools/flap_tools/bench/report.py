"""What the `flap bench` modules share: a stopwatch, number formatting, rates and key=value result lines."""
from __future__ import annotations

import math
import time


class Stopwatch:
    """`with Stopwatch() as sw: ...`; then sw.s is the block's wall time in seconds (perf_counter)."""

    def __enter__(self) -> 'Stopwatch':
        self.s = math.nan
        self._t0 = time.perf_counter()
        return self

    def __exit__(self, *exc) -> bool:
        self.s = time.perf_counter() - self._t0
        return False


def fmt(v, spec: str = '.4g') -> str:
    """A number for a table cell; 'n/a' for None or a non-finite value."""
    return 'n/a' if v is None or not math.isfinite(v) else format(v, spec)


def per_minute(n: int, wall_s: float) -> float:
    """n events in wall_s seconds as events per minute (nan for no time)."""
    return 60.0 * n / wall_s if wall_s > 0 else float('nan')


def key_values(*items: tuple) -> str:
    """'name=value ...' from (name, value, format spec) triples: the machine-readable result lines."""
    return ' '.join(f'{name}={format(value, spec)}' for name, value, spec in items)
