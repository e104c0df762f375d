"""Executors: run a picklable function over many items, yielding results as they finish.

One interface, four back ends:

    with make_executor('local', workers=None) as ex:          # process pool, all cores
        for item, outcome in ex.map_unordered(fn, items):
            ...                                                 # outcome: Outcome(ok, value, reason)

- `SerialExecutor` ('serial'): in this process, in order (baseline for `flap bench sweep`, `--only`).
- `LocalPoolExecutor` ('local', the default): a spawn-context process pool with one worker per core.
  A worker that dies (segfault, OOM kill) breaks the pool and loses every run in flight: the pool is
  rebuilt and those runs are re-run one at a time, so the culprit is found; a run that kills its
  worker when it runs alone (`max_crashes` times in all) is reported as failed, the others go on.
- `DaskExecutor` ('dask'): a Dask distributed cluster at `address` (tcp://host:port, or a scheduler
  file). Without an address it starts a LocalCluster bound to 127.0.0.1 (no dashboard) and shuts it
  down on close. Dask itself retries a task whose worker died (distributed.scheduler.allowed-failures)
  before it reports KilledWorker, which becomes a failed outcome here.
- `RayExecutor` ('ray'): the same interface on Ray (`ray.init(address)`, remote tasks, `ray.wait`).
  Ray is not installed with this project; the class imports it only when used and says how to get it.

`fn` must be importable by name in the workers (a module-level function), and items picklable.
`fn` should catch its own exceptions (the sweep's run function does, to record a reason); anything
that still escapes, or a lost worker, becomes Outcome(ok=False, reason=...).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

from flap_tools.sweep import _worker

EXECUTORS = ('local', 'serial', 'dask', 'ray')


@dataclass(frozen=True)
class Outcome:
    """What became of one item: ok with fn's return value, or not ok with a one-line reason."""

    ok: bool
    value: Any = None
    reason: str = ''


def _reason(exc: BaseException) -> str:
    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return last.replace('\n', ' ')


def cpu_count() -> int:
    """Cores this process may use (affinity-aware)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class Executor:
    """Base class: `map_unordered(fn, items)` yields (item, Outcome) as items finish; `close()`."""

    name = 'base'
    workers = 1

    def map_unordered(self, fn: Callable, items: Iterable) -> Iterator[tuple[Any, Outcome]]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def abort(self) -> None:
        """Stop now (interrupt): runs in flight are dropped, nothing waits for them."""
        self.close()

    def describe(self) -> str:
        return f'{self.name} ({self.workers} workers)'

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.abort()
        else:
            self.close()
        return False


class SerialExecutor(Executor):
    """Runs each item in this process, in order."""

    name = 'serial'

    def map_unordered(self, fn, items):
        for item in items:
            try:
                yield item, Outcome(True, fn(item))
            except Exception as exc:  # noqa: BLE001 - recorded as the run's reason
                yield item, Outcome(False, reason=_reason(exc))


class LocalPoolExecutor(Executor):
    """A process pool on this machine (spawn context: no inherited threads or MuJoCo state)."""

    name = 'local'

    def __init__(self, workers: int | None = None, max_crashes: int = 2):
        self.workers = int(workers or cpu_count())
        if self.workers < 1:
            raise ValueError(f'workers must be >= 1, got {workers}')
        self.max_crashes = max_crashes
        self._pool: ProcessPoolExecutor | None = None

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context('spawn'),
                                   initializer=_worker.init, initargs=(_worker.worker_env(),))

    def map_unordered(self, fn, items):
        items = list(items)
        pending = list(range(len(items)))  # positions not yet submitted, in order
        suspects: list[int] = []  # in flight when the pool broke: re-run one at a time
        crashes = [0] * len(items)
        if self._pool is None:
            self._pool = self._new_pool()
        inflight: dict = {}
        window = 2 * self.workers  # bounded queue: a crash loses at most this many runs in flight
        while pending or inflight or suspects:
            alone = bool(suspects)
            broken: list[int] = []
            try:
                if alone and not inflight:
                    k = suspects[0]
                    inflight[self._pool.submit(fn, items[k])] = k
                    suspects.pop(0)
                while not alone and pending and len(inflight) < window:
                    k = pending[0]
                    inflight[self._pool.submit(fn, items[k])] = k
                    pending.pop(0)
            except BrokenProcessPool:
                # A worker died since the last wait (submit refuses); the runs in flight are lost.
                broken += list(inflight.values())
                inflight.clear()
            if inflight:
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for fut in done:
                    k = inflight.pop(fut)
                    exc = fut.exception()
                    if exc is None:
                        yield items[k], Outcome(True, fut.result())
                    elif isinstance(exc, BrokenProcessPool):
                        broken.append(k)
                    else:
                        yield items[k], Outcome(False, reason=_reason(exc))
                if broken:
                    broken += list(inflight.values())
                    inflight.clear()
            if broken or self._pool_is_broken():
                # The pool is unusable: rebuild it; every run lost with it is re-run alone.
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._new_pool()
                for k in sorted(set(broken)):
                    crashes[k] += 1
                    if (alone and crashes[k] >= self.max_crashes) or crashes[k] > self.max_crashes:
                        yield items[k], Outcome(False, reason=(
                            f'worker process died while this run was in flight ({crashes[k]} times, '
                            f'the last time alone: segfault, abort or out of memory)'))
                    elif k not in suspects:
                        suspects.append(k)

    def _pool_is_broken(self) -> bool:
        return bool(getattr(self._pool, '_broken', False))

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def abort(self):
        if self._pool is not None:
            # concurrent.futures has no public way to stop running work before Python 3.14
            # (terminate_workers); the pool's process table is the only handle on its workers.
            for proc in list(getattr(self._pool, '_processes', {}).values()):
                proc.terminate()
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskExecutor(Executor):
    """Dask distributed: an existing cluster at `address`, or a LocalCluster on 127.0.0.1."""

    name = 'dask'

    def __init__(self, address: str | None = None, workers: int | None = None, connect_timeout_s: float = 30.0):
        from distributed import Client, LocalCluster

        self._cluster = None
        timeout = f'{connect_timeout_s}s'
        if address:
            if address.endswith('.json'):
                self.client = Client(scheduler_file=address, timeout=timeout)
            else:
                self.client = Client(address, timeout=timeout)
        else:
            import dask

            # The workers' statistical profiler samples the task thread every 10 ms: a cost on
            # Python-heavy runs that a sweep has no use for (a dashboard is off anyway).
            with dask.config.set({'distributed.worker.profile.enabled': False}):
                self._cluster = LocalCluster(n_workers=int(workers or cpu_count()), threads_per_worker=1,
                                             processes=True, host='127.0.0.1', dashboard_address=None,
                                             scheduler_port=0, silence_logs=40)
            self.client = Client(self._cluster, timeout='30s')
        self.address = self.client.scheduler.address
        self.workers = max(1, sum(self.client.nthreads().values()))

    def describe(self):
        return f'dask at {self.address} ({self.workers} worker threads)'

    def map_unordered(self, fn, items):
        from distributed import as_completed

        items = list(items)
        futures = self.client.map(fn, items, pure=False)
        where = {f.key: k for k, f in enumerate(futures)}
        for fut, res in as_completed(futures, with_results=True, raise_errors=False):
            k = where[fut.key]
            if fut.status == 'error' or isinstance(res, BaseException):
                yield items[k], Outcome(False, reason=_reason(res) if isinstance(res, BaseException)
                                        else 'dask task failed')
            else:
                yield items[k], Outcome(True, res)
            fut.release()

    def close(self):
        try:
            self.client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()
                self._cluster = None


class RayExecutor(Executor):
    """Ray: `ray.init(address)` (None: a local Ray on this machine), one remote task per item."""

    name = 'ray'

    def __init__(self, address: str | None = None, workers: int | None = None):
        try:
            import ray
        except ImportError:
            raise RuntimeError('the ray executor needs Ray, which this project does not install. Fix: '
                               'pip install "ray[default]" into .venv, or use --executor dask') from None
        self._ray = ray
        kwargs = {'address': address} if address else {'num_cpus': int(workers or cpu_count()),
                                                       'include_dashboard': False}
        ray.init(ignore_reinit_error=True, **kwargs)
        self.workers = int(ray.cluster_resources().get('CPU', 1))

    def map_unordered(self, fn, items):
        ray = self._ray
        items = list(items)
        remote = ray.remote(fn)
        refs = {remote.remote(item): k for k, item in enumerate(items)}
        left = list(refs)
        while left:
            done, left = ray.wait(left, num_returns=1)
            ref = done[0]
            try:
                yield items[refs[ref]], Outcome(True, ray.get(ref))
            except Exception as exc:  # noqa: BLE001 - a task error or a lost worker
                yield items[refs[ref]], Outcome(False, reason=_reason(exc))

    def close(self):
        self._ray.shutdown()


def make_executor(kind: str = 'local', address: str | None = None, workers: int | None = None,
                  connect_timeout_s: float = 30.0) -> Executor:
    """The executor named kind (one of EXECUTORS); connect_timeout_s: for a cluster at an address."""
    if kind == 'local':
        return LocalPoolExecutor(workers)
    if kind == 'serial':
        return SerialExecutor()
    if kind == 'dask':
        return DaskExecutor(address, workers, connect_timeout_s)
    if kind == 'ray':
        return RayExecutor(address, workers)
    raise ValueError(f'unknown executor {kind!r}; choose one of {", ".join(EXECUTORS)}')
