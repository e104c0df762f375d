"""Executors, results and resume: the generic sweep machinery, driven by a small pure run function.

The machinery takes any picklable run function, so these tests use sweep_toyfn.toy_run (fast, known
answer); test_sweep_end_to_end.py drives the same machinery with the real embedded runner.
"""
from __future__ import annotations

import copy
import json
import math
import os
import socket
from pathlib import Path

import pytest

import sweep_toyfn
from flap_tools.sweep.driver import run_sweep
from flap_tools.sweep.executors import DaskExecutor, LocalPoolExecutor, SerialExecutor
from flap_tools.sweep.results import JOURNAL, ResultsError, ResultsStore, read_results
from flap_tools.sweep.spec import spec_from_dict

HERE = Path(__file__).resolve().parent
BASE = {'robot': 'xwing', 'duration_s': 1.0, 'toy': {'x': 0.0, 'y': 0.0}}
VOLATILE = ('wall_s',)


def spec(draws=3, extra=None, seed=5):
    params = {'toy.x': {'values': [1.0, 2.0, 3.0]},
              'toy.y': {'distribution': 'uniform', 'low': 0.0, 'high': 0.4}}
    params.update(extra or {})
    return spec_from_dict({'seed': seed, 'base': {'scenario': 'inline'}, 'draws': draws, 'parameters': params,
                           'metrics': ['psi_max', 'psi_rms']}, '<test>', base_scenario=copy.deepcopy(BASE))


def stable(rows):
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in rows]


def same_rows(a, b):
    a, b = stable(a), stable(b)
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            x, y = ra[k], rb[k]
            assert x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)), (k, x, y)


def test_serial_and_pool_give_the_same_rows_whatever_the_order(tmp_path):
    s = spec()
    with SerialExecutor() as ex:
        run_sweep(s, tmp_path / 'serial', ex, run_fn=sweep_toyfn.toy_run, progress=False,
                  indices=list(reversed(range(s.n_runs))))
    with LocalPoolExecutor(2) as ex:
        out = run_sweep(s, tmp_path / 'pool', ex, run_fn=sweep_toyfn.toy_run, progress=False)
    assert out.runs == s.n_runs == 9 and out.failed == 0
    a, b = read_results(tmp_path / 'serial', s), read_results(tmp_path / 'pool', s)
    same_rows(a, b)
    assert [r['index'] for r in b] == list(range(9))
    r4 = s.run(4)
    assert b[4]['seed'] == r4.seed and b[4]['toy.y'] == r4.params['toy.y']
    assert b[4]['psi_max'] == sweep_toyfn.toy_run(r4)['psi_max']  # one run alone reproduces its row


def test_resume_runs_only_what_is_missing(tmp_path):
    s = spec()
    with LocalPoolExecutor(2) as ex:
        first = run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False, indices=range(4))
        assert first.runs == 4 and first.total_rows == 4
        before = {r['index']: r for r in read_results(tmp_path, s)}
        with pytest.raises(ResultsError, match='--resume'):
            run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False)
        again = run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False, resume=True)
    assert again.runs == 5 and again.skipped == 4 and again.total_rows == 9
    after = read_results(tmp_path, s)
    assert [r['index'] for r in after] == list(range(9))
    for i in range(4):  # rows already there are kept as they were, not re-run
        assert after[i]['wall_s'] == before[i]['wall_s']
    # Nothing missing: resume runs nothing.
    with SerialExecutor() as ex:
        assert run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False, resume=True).runs == 0


def test_a_killed_sweep_loses_no_finished_run(tmp_path):
    """Journal lines are written as runs end; the table may lag. A torn last line is ignored."""
    s = spec()
    store = ResultsStore(tmp_path, s, flush_every=1000, flush_s=1e9)  # table never rewritten
    for i in range(3):
        store.add(sweep_toyfn.toy_run(s.run(i)))
    store._journal.write('{"index": 3, "seed": 1, "sta')  # killed mid-line
    store._journal.flush()  # no close(): as after kill -9
    assert not (tmp_path / 'results.parquet').exists()
    assert [r['index'] for r in read_results(tmp_path, s)] == [0, 1, 2]
    with SerialExecutor() as ex:
        out = run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False, resume=True)
    assert out.runs == 6 and out.skipped == 3
    assert [r['index'] for r in read_results(tmp_path, s)] == list(range(9))


def test_resume_refuses_a_changed_spec(tmp_path):
    with SerialExecutor() as ex:
        run_sweep(spec(), tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False, indices=range(2))
        with pytest.raises(ResultsError, match='different spec'):
            run_sweep(spec(seed=6), tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False, resume=True)


def test_failing_runs_are_recorded_and_the_sweep_goes_on(tmp_path):
    s = spec(draws=2, extra={'toy.fail': {'values': [False, True]}})
    with LocalPoolExecutor(2) as ex:
        out = run_sweep(s, tmp_path / 'a', ex, run_fn=sweep_toyfn.toy_run, progress=False)
        assert out.runs == 12 and out.failed == 6
        rows = read_results(tmp_path / 'a', s)
        for r in rows:
            if r['toy.fail']:
                assert r['status'] == 'failed' and 'toy failure' in r['reason'] and math.isnan(r['psi_max'])
            else:
                assert r['status'] == 'ok' and math.isfinite(r['psi_max'])
        # A function that raises: the executor records the exception as the reason.
        out = run_sweep(s, tmp_path / 'b', ex, run_fn=sweep_toyfn.raising_run, progress=False)
    rows = read_results(tmp_path / 'b', s)
    assert out.failed == 12 and all(r['reason'] == f'RuntimeError: boom in run {r["index"]}' for r in rows)


def test_a_dying_worker_is_recorded_and_the_pool_recovers(tmp_path):
    s = spec(draws=1, extra={'toy.crash': {'values': [False, True]}})
    with LocalPoolExecutor(2, max_crashes=2) as ex:
        out = run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False)
    rows = read_results(tmp_path, s)
    assert out.runs == 6 and len(rows) == 6
    crashed = [r for r in rows if r['toy.crash']]
    assert crashed and all(r['status'] == 'failed' and 'worker process died' in r['reason'] for r in crashed)
    healthy = [r for r in rows if not r['toy.crash']]
    assert healthy and all(r['status'] == 'ok' for r in healthy)  # re-run alone, they finish


def test_csv_when_parquet_is_not_wanted(tmp_path):
    s = spec()
    with SerialExecutor() as ex:
        run_sweep(s, tmp_path / 'csv', ex, run_fn=sweep_toyfn.toy_run, progress=False, fmt='csv')
        run_sweep(s, tmp_path / 'pq', ex, run_fn=sweep_toyfn.toy_run, progress=False)
    assert (tmp_path / 'csv' / 'results.csv').is_file() and not (tmp_path / 'csv' / 'results.parquet').exists()
    os.remove(tmp_path / 'csv' / JOURNAL)  # read back from the CSV alone
    os.remove(tmp_path / 'pq' / JOURNAL)
    a, b = read_results(tmp_path / 'csv', s), read_results(tmp_path / 'pq', s)
    assert len(a) == 9
    for ra, rb in zip(stable(a), stable(b)):
        for k in ra:
            if isinstance(ra[k], float) and not math.isnan(ra[k]):
                assert ra[k] == pytest.approx(rb[k], rel=1e-15)
            elif not isinstance(ra[k], float):
                assert ra[k] == rb[k], k


def _listening_ports():
    """(address, port) of every TCP socket in LISTEN state (from /proc/net/tcp{,6})."""
    out = []
    for name in ('/proc/net/tcp', '/proc/net/tcp6'):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for ln in lines:
            f = ln.split()
            if f[3] == '0A':
                addr, port = f[1].split(':')
                out.append((addr, int(port, 16)))
    return out


def test_dask_local_cluster_on_loopback_gives_the_pool_results(tmp_path, monkeypatch):
    # Dask's worker processes import the run function by name: let them find sweep_toyfn.
    monkeypatch.setenv('PYTHONPATH', os.pathsep.join([str(HERE), os.environ.get('PYTHONPATH', '')]))
    s = spec()
    with LocalPoolExecutor(2) as ex:
        run_sweep(s, tmp_path / 'pool', ex, run_fn=sweep_toyfn.toy_run, progress=False)
    ex = DaskExecutor(address=None, workers=2)
    try:
        assert ex.address.startswith('tcp://127.0.0.1:')
        ports = {int(a.rsplit(':', 1)[1]) for a in [ex.address, *ex.client.scheduler_info()['workers']]}
        listening = _listening_ports()
        for port in ports:
            addrs = {a for a, p in listening if p == port}
            assert addrs and addrs <= {'0100007F', '00000000000000000000000001000000'}, (port, addrs)
        out = run_sweep(s, tmp_path / 'dask', ex, run_fn=sweep_toyfn.toy_run, progress=False)
        assert out.runs == 9 and out.failed == 0
        # A second sweep through the same cluster, with failures, also completes.
        sf = spec(draws=1, extra={'toy.fail': {'values': [False, True]}})
        out = run_sweep(sf, tmp_path / 'dask_fail', ex, run_fn=sweep_toyfn.toy_run, progress=False)
        assert out.runs == 6 and out.failed == 3
    finally:
        ex.close()
    same_rows(read_results(tmp_path / 'pool', s), read_results(tmp_path / 'dask', s))
    with pytest.raises(OSError):  # the scheduler is gone
        socket.create_connection(('127.0.0.1', int(ex.address.rsplit(':', 1)[1])), timeout=1).close()


def test_journal_is_json_lines(tmp_path):
    s = spec(draws=1)
    with SerialExecutor() as ex:
        run_sweep(s, tmp_path, ex, run_fn=sweep_toyfn.toy_run, progress=False)
    lines = (tmp_path / JOURNAL).read_text().splitlines()
    assert len(lines) == 3 and {json.loads(x)['index'] for x in lines} == {0, 1, 2}
    meta = json.loads((tmp_path / 'sweep.json').read_text())
    assert meta['digest'] == s.digest and meta['n_runs'] == 3
