"""`flap bench sweep`: sweep throughput, local pool versus a serial loop, and the Dask executor's overhead.

Measured in one invocation, on the same runs:
1. serial: the runs one after another in this process (the baseline);
2. local pool: the same runs on LocalPoolExecutor with every core, warm (and the first, cold sweep
   reported apart); speed-up = serial wall / pool wall (ideal: the number of cores);
3. Dask: a LocalCluster on 127.0.0.1 with as many single-thread workers, warmed up, then the same short
   runs on it and on the warm local pool: overhead per run = (Dask wall - pool wall) / runs; and the
   round trip of an empty task on both.
Each timing is repeated (--repeat, serial and pool interleaved); the fastest repetitions are compared
(least disturbed on a shared machine) and the medians printed beside them.

Workloads: `runner` (default): the real embedded runner on a short scenario (the spec
config/sweeps/bench.yaml unless --spec); `cpu`: a fixed numpy computation of about --cpu-ms, to measure the
executors alone, e.g. where no simulator is installed.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import replace

from flap_tools.bench.report import Stopwatch, key_values, per_minute
from flap_tools.sweep.executors import DaskExecutor, LocalPoolExecutor, SerialExecutor, cpu_count
from flap_tools.sweep.spec import RunSpec, load_spec
from flap_msgs_py.config import config_path


def noop(item):
    """An empty task: its round trip is the executor's own cost."""
    return item


def cpu_task(run: RunSpec) -> dict:
    """A deterministic numpy computation of about scenario['cpu_ms'] ms (executor-only workload)."""
    import numpy as np

    from flap_tools.sweep.runfn import base_row

    row = base_row(run)
    t0 = time.perf_counter()
    n = int(run.scenario.get('cpu_iters', 200))
    a = np.random.default_rng(run.seed).standard_normal((64, 64))
    acc = 0.0
    for _ in range(n):
        a = np.tanh(a @ a.T / 64.0)
        acc += float(a[0, 0])
    row.update(status='ok', wall_s=time.perf_counter() - t0)
    for m in run.metrics:
        row[m] = acc
    return row


def _calibrate_cpu(target_ms: float) -> int:
    probe = RunSpec(0, 1, {}, {'cpu_iters': 200}, ('psi_max',))
    cpu_task(probe)  # warm
    t0 = time.perf_counter()
    cpu_task(probe)
    per_iter = (time.perf_counter() - t0) / 200
    return max(1, int(target_ms / 1000.0 / per_iter))


def _timed(executor, fn, items) -> tuple[float, int]:
    bad = 0
    with Stopwatch() as sw:
        for _, out in executor.map_unordered(fn, items):
            if not out.ok or (isinstance(out.value, dict) and out.value.get('status') != 'ok'):
                bad += 1
    return sw.s, bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap bench sweep', description=__doc__.split('\n\n')[0])
    ap.add_argument('--workload', choices=('runner', 'cpu'), default='runner')
    ap.add_argument('--spec', default=None, help='sweep spec of the runner workload (default: config/sweeps/bench.yaml)')
    ap.add_argument('--runs', type=int, default=None, help='runs per executor (default: 4 per core)')
    ap.add_argument('--workers', type=int, default=None, help='pool/cluster workers (default: all cores)')
    ap.add_argument('--dask-runs', type=int, default=None, help='short runs for the Dask overhead (default: --runs)')
    ap.add_argument('--noop-tasks', type=int, default=200, help='empty tasks for the round-trip figure')
    ap.add_argument('--cpu-ms', type=float, default=300.0, help='cpu workload: milliseconds per run')
    ap.add_argument('--no-dask', action='store_true', help='skip the Dask part')
    ap.add_argument('--repeat', type=int, default=3, help='repetitions of each timing (fastest and median shown)')
    args = ap.parse_args(argv)
    from flap_msgs_py.env import ensure_local_dds

    ensure_local_dds()
    cores = cpu_count()
    workers = args.workers or cores
    n = args.runs or 4 * workers
    if args.workload == 'runner':
        spec = load_spec(args.spec or config_path('sweeps/bench.yaml'))
        from flap_tools.sweep.runfn import execute_run as fn
        items = [spec.run(i % spec.n_runs) for i in range(n)]
        items = [replace(r, index=i) for i, r in enumerate(items)]
        what = f'embedded runner, spec {spec.source} (scenario {spec.scenario_name}, ' \
               f'duration={items[0].scenario.get("duration")} s)'
    else:
        fn = cpu_task
        iters = _calibrate_cpu(args.cpu_ms)
        items = [RunSpec(i, 1000 + i, {}, {'cpu_iters': iters}, ('psi_max',)) for i in range(n)]
        what = f'cpu workload ({iters} numpy iterations, about {args.cpu_ms:.0f} ms)'
    print(f'flap bench sweep: {n} runs of {what}; {cores} cores, {workers} workers, '
          f'load average {os.getloadavg()[0]:.2f}')

    # The machine may be shared: each timing is repeated, serial and pool interleaved, and the
    # fastest repetition of each is compared (the one least disturbed), the median given beside it.
    reps = max(1, args.repeat)
    SerialExecutor().map_unordered(fn, items[:1]).__next__()  # imports and JIT here: not timed

    # local pool, cold (as a user sees it: process start-up, imports and JIT included)
    t0 = time.perf_counter()
    pool = LocalPoolExecutor(workers)
    _, bad_p = _timed(pool, fn, items)
    t_cold = time.perf_counter() - t0
    serial, warm_pool = [], []
    bad_s = 0
    for _ in range(reps):
        t, bad_s = _timed(SerialExecutor(), fn, items)
        serial.append(t)
        warm_pool.append(_timed(pool, fn, items)[0])
    s_min, p_min = min(serial), min(warm_pool)
    ratio, ratio_med = s_min / p_min, statistics.median(serial) / statistics.median(warm_pool)
    print(f'serial:      runs={n} failed={bad_s} wall_s={s_min:.3f} (median {statistics.median(serial):.3f} '
          f'of {reps}) runs_per_min={per_minute(n, s_min):.1f}')
    print(f'local pool:  runs={n} failed={bad_p} wall_s={p_min:.3f} (median {statistics.median(warm_pool):.3f} '
          f'of {reps}) runs_per_min={per_minute(n, p_min):.1f} (warm)')
    print(f'local pool:  first sweep on a fresh pool wall_s={t_cold:.3f} runs_per_min={per_minute(n, t_cold):.1f} '
          f'(cold: worker start-up, imports and JIT included)')
    print(f'speedup_local_vs_serial={ratio:.2f} (median {ratio_med:.2f}; cold {s_min / t_cold:.2f}) '
          f'cores={cores} workers={workers} ideal={min(workers, cores)}')
    if args.no_dask:
        pool.close()
        return 0

    # Dask overhead on short runs, both executors warm, interleaved
    m = args.dask_runs or n
    short = items[:m] if m <= n else [replace(items[i % n], index=i) for i in range(m)]
    t0 = time.perf_counter()
    dask = DaskExecutor(None, workers)
    t_dask_start = time.perf_counter() - t0
    try:
        warm = [replace(short[i % len(short)], index=i) for i in range(3 * workers)]
        _timed(dask, fn, warm)  # warm: imports and JIT in every worker
        t_dask, t_pool2 = [], []
        bad_d = 0
        for _ in range(reps):
            t, bad_d = _timed(dask, fn, short)
            t_dask.append(t)
            t_pool2.append(_timed(pool, fn, short)[0])
        k = args.noop_tasks
        t_noop_dask, _ = _timed(dask, noop, list(range(k)))
        t_noop_pool, _ = _timed(pool, noop, list(range(k)))
    finally:
        dask.close()
        pool.close()
    over = (min(t_dask) - min(t_pool2)) / m
    over_med = (statistics.median(t_dask) - statistics.median(t_pool2)) / m
    print(f'dask:        LocalCluster at {dask.address} ({workers} workers), start-up {t_dask_start:.2f} s')
    print(f'dask:        runs={m} failed={bad_d} wall_s={min(t_dask):.3f} vs local pool wall_s={min(t_pool2):.3f} '
          f'-> dask_overhead_per_run_ms={1000 * over:.1f} (median {1000 * over_med:.1f})')
    print(f'empty task round trip ({k} tasks): dask {1000 * t_noop_dask / k:.2f} ms/task, '
          f'local pool {1000 * t_noop_pool / k:.2f} ms/task')
    print('bench_sweep: ' + key_values(('speedup_local_vs_serial', ratio, '.2f'),
                                       ('dask_overhead_per_run_ms', 1000 * over, '.1f'),
                                       ('serial_runs_per_min', per_minute(n, s_min), '.1f'),
                                       ('local_runs_per_min', per_minute(n, p_min), '.1f')))
    return 0


if __name__ == '__main__':
    sys.exit(main())
