"""One sweep run: scenario -> embedded runner -> bag -> metrics -> one results row.

`execute_run(run)` is the function the executors ship to their workers. It never raises: an
exception, a run the runner ended early (robot lost, diverged) or a non-finite metric becomes a row
with status 'failed' or 'diverged' and a one-line reason, so one bad run never stops a sweep.
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from .results import STATUS_DIVERGED, STATUS_FAILED, STATUS_OK
from .spec import RunSpec, get_path

_ABSENT = object()

# The runner's end reasons that mean "ran the whole scenario".
COMPLETE_REASONS = ('duration', 'completed', 'complete', 'done', 'finished', 'end', 'ok', 'duration_reached')


def run_dir_name(index: int) -> str:
    return f'run_{index:05d}'


def _field(obj: Any, *names: str, default: Any = None) -> Any:
    for n in names:
        if isinstance(obj, dict) and n in obj:
            return obj[n]
        if hasattr(obj, n):
            return getattr(obj, n)
    return default


def base_row(run: RunSpec) -> dict:
    """The columns every row has before the run: index, seed, parameters."""
    row = {'index': run.index, 'seed': run.seed, 'status': STATUS_FAILED, 'reason': '', 'wall_s': math.nan,
           'sim_time_s': math.nan, 'end_reason': '', 'window_start_s': math.nan, 'window_end_s': math.nan,
           'bag': ''}
    row.update(run.params)
    for m in run.metrics:
        row[m] = math.nan
    return row


def execute_run(run: RunSpec) -> dict:
    """Run one scenario with the embedded runner and collect its metrics (see module docstring)."""
    t0 = time.perf_counter()
    row = base_row(run)
    keep = run.keep_bag_dir is not None
    out_dir = Path(run.keep_bag_dir) / run_dir_name(run.index) if keep else Path(tempfile.mkdtemp(prefix='flap_sweep_'))
    try:
        from flap_sim.runner import run_scenario
        from flap_control.analysis.metrics import analyze_bag

        if keep and out_dir.exists():
            shutil.rmtree(out_dir)  # a re-run replaces the old bag, never mixes with it
        out_dir.mkdir(parents=True, exist_ok=True)
        result = run_scenario(dict(run.scenario), out_dir=str(out_dir), seed=run.seed, progress=False)
        end = str(_field(result, 'end_reason', 'reason', default='') or '')
        row['end_reason'] = end
        sim_t = _field(result, 'sim_time_s', 'sim_time', default=None)
        row['sim_time_s'] = float(sim_t) if sim_t is not None else math.nan
        bag = _field(result, 'bag_path', 'bag', 'path', default=None)
        if bag is None:
            raise RuntimeError(f'the runner returned no bag path ({result!r})')
        if keep:
            row['bag'] = str(bag)
        metrics = analyze_bag(bag)
        window = metrics.get('window_s')
        if isinstance(window, (list, tuple)) and len(window) == 2:
            row['window_start_s'], row['window_end_s'] = (float(w) if w is not None else math.nan for w in window)
        absent, not_applicable = [], []
        for m in run.metrics:
            v = get_path(metrics, m, default=_ABSENT)
            if v is _ABSENT:
                absent.append(m)
            elif v is None:
                not_applicable.append(m)  # e.g. pos_err_* of an attitude task
            elif isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f'metric {m!r} is not a number ({type(v).__name__}); pick a number of '
                                f'analyze_bag, e.g. psi_max or upsilon.torque_x')
            else:
                row[m] = float(v)
        if absent:
            raise KeyError(f'analyze_bag gave no {absent} (it gives {sorted(metrics)})')
        bad = [m for m in run.metrics if m not in not_applicable and not math.isfinite(row[m])]
        if end and end.lower() not in COMPLETE_REASONS:
            row['status'], row['reason'] = STATUS_DIVERGED, f'runner ended early: {end}'
        elif bad:
            row['status'], row['reason'] = STATUS_DIVERGED, f'non-finite metric(s): {", ".join(bad)}'
        else:
            row['status'] = STATUS_OK
            if not_applicable:
                row['reason'] = f'not applicable to this run: {", ".join(not_applicable)}'
    except Exception as exc:  # noqa: BLE001 - recorded as the run's reason, the sweep goes on
        tb = traceback.extract_tb(exc.__traceback__)
        where = f' at {os.path.basename(tb[-1].filename)}:{tb[-1].lineno}' if tb else ''
        msg = ' '.join(f'{type(exc).__name__}: {exc}'.split())
        row['status'], row['reason'] = STATUS_FAILED, (msg[:400] + where)
    finally:
        if not keep:
            shutil.rmtree(out_dir, ignore_errors=True)
    row['wall_s'] = time.perf_counter() - t0
    return row
