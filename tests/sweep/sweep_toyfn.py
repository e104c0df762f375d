"""A small pure run function for the generic executor/results/resume tests (not a simulator).

The sweep machinery (executors, results, resume) takes any picklable run function; these tests
exercise it with one that is fast and whose answer is known, and the end-to-end tests use the real
embedded runner. toy_run's metrics are a deterministic function of the run's parameters and seed.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from flap_tools.sweep.runfn import base_row


def toy_run(run):
    row = base_row(run)
    t0 = time.perf_counter()
    p = run.scenario
    if p.get('toy', {}).get('crash'):
        os._exit(3)  # a worker dying outright (like a segfault)
    if p.get('toy', {}).get('fail'):
        row['reason'] = 'ValueError: toy failure requested'
        row['wall_s'] = time.perf_counter() - t0
        return row
    x = float(p.get('toy', {}).get('x', 0.0))
    y = float(p.get('toy', {}).get('y', 0.0))
    noise = np.random.default_rng(run.seed).normal(0.0, 0.01)
    row['psi_max'] = (x - 2.0) ** 2 + (y - 0.2) ** 2 + noise
    row['psi_rms'] = math.sqrt(abs(row['psi_max'])) if 'psi_rms' in run.metrics else math.nan
    sleep_s = float(p.get('toy', {}).get('sleep_s', 0.0))
    if sleep_s:
        time.sleep(sleep_s)
    row['status'] = 'ok'
    row['wall_s'] = time.perf_counter() - t0
    return row


def raising_run(run):
    raise RuntimeError(f'boom in run {run.index}')
