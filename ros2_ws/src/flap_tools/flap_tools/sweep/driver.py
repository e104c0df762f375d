"""Drive a sweep: the runs still missing from the output folder, on an executor, rows saved as they end."""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from flap_tools.sweep.executors import Executor, Outcome
from flap_tools.sweep.results import STATUS_FAILED, ResultsStore
from flap_tools.sweep.runfn import base_row, execute_run
from flap_tools.sweep.spec import RunSpec, SweepSpec


@dataclass(frozen=True)
class SweepOutcome:
    """What one invocation did: runs executed now, how many of them failed, wall time (s), and totals."""

    runs: int
    failed: int
    wall_s: float
    total_rows: int
    total_failed: int
    skipped: int
    results_path: Path


def row_from_outcome(run: RunSpec, outcome: Outcome) -> dict:
    """The row of a run: fn's row when it returned one, else a failed row with the executor's reason."""
    if outcome.ok and isinstance(outcome.value, dict):
        return outcome.value
    row = base_row(run)
    row['status'] = STATUS_FAILED
    row['reason'] = outcome.reason if not outcome.ok else f'run function returned {type(outcome.value).__name__}'
    return row


def run_sweep(spec: SweepSpec, out_dir: str | Path, executor: Executor, resume: bool = False,
              keep_bags: bool = False, progress: bool = True, run_fn: Callable = execute_run,
              fmt: str | None = None, indices=None) -> SweepOutcome:
    """Run every run of spec not yet in out_dir (all of them, or `indices`), recording rows as they end.

    run_fn(RunSpec) -> row dict runs in the workers (default: execute_run, the embedded runner).
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    bag_dir = str((out_dir / 'runs').resolve()) if keep_bags else None
    with ResultsStore(out_dir, spec, resume=resume, fmt=fmt) as store:
        wanted = range(spec.n_runs) if indices is None else indices
        done = store.done()
        todo = [i for i in wanted if i not in done]
        runs = spec.runs(todo, keep_bag_dir=bag_dir)
        failed = 0
        bar = None
        if progress and runs:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), desc=f'{spec.name} [{executor.describe()}]', unit='run',
                       file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
        try:
            for run, outcome in executor.map_unordered(run_fn, runs):
                row = row_from_outcome(run, outcome)
                store.add(row)
                if row.get('status') != 'ok':
                    failed += 1
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(failed=failed, refresh=False)
        finally:
            if bar is not None:
                bar.close()
        total = len(store.rows)
        total_failed = sum(1 for r in store.rows.values() if r['status'] != 'ok')
        path = store.path
    wall = time.perf_counter() - t0
    return SweepOutcome(runs=len(runs), failed=failed, wall_s=wall, total_rows=total,
                        total_failed=total_failed, skipped=len(done & set(wanted)), results_path=path)


def finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)
