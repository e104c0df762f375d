"""`flap sweep SPEC.yaml --out DIR`: parameter sweeps and Monte Carlo studies over the embedded runner.

    flap sweep config/sweeps/gain_attitude_a.yaml --out out/gain            # local pool, all cores
    flap sweep SPEC --out DIR --resume                                      # only the missing runs
    flap sweep SPEC --out DIR --executor dask --address tcp://127.0.0.1:8786
    flap sweep SPEC --out DIR --only 17                                     # re-run run 17 alone
    flap sweep SPEC --list                                                  # the runs, not run
    flap sweep SPEC --out DIR --set duration=4                              # shorter runs, same draws

Writes DIR/results.parquet (DIR/results.csv without pyarrow), DIR/results.jsonl (journal),
DIR/plots/*.png, DIR/summary.md, optionally DIR/runs/run_NNNNN/ bags (--keep-bags). The last line
printed is `runs=<int> failed=<int> wall_s=<float>` for the runs executed by this invocation.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from flap_msgs_py.config import ConfigError
from flap_msgs_py.env import ensure_local_dds

from flap_tools.sweep.executors import EXECUTORS, make_executor
from flap_tools.sweep.results import ResultsError, read_results
from flap_tools.sweep.spec import load_spec


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='flap sweep', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('spec', help='sweep spec YAML (see config/sweeps/)')
    ap.add_argument('--out', help='output folder (results, plots, summary)')
    ap.add_argument('--executor', choices=EXECUTORS, default=None,
                    help='local process pool (default), serial, dask (needs no --address: then a '
                         'LocalCluster on 127.0.0.1), ray (not installed by this project)')
    ap.add_argument('--address', help='cluster scheduler address (tcp://host:port or scheduler .json '
                                      'file for dask); implies --executor dask unless one is named')
    ap.add_argument('--connect-timeout-s', type=float, default=30.0,
                    help='seconds to wait for the cluster at --address (default 30)')
    ap.add_argument('--workers', type=int, default=None, help='workers for local pools (default: all cores)')
    ap.add_argument('--resume', action='store_true', help='keep DIR\'s results and run only what is missing')
    ap.add_argument('--keep-bags', action='store_true', help='keep each run\'s MCAP in DIR/runs/run_NNNNN/')
    ap.add_argument('--only', type=int, metavar='INDEX', help='run this one run here, print its row and '
                                                               'compare it with DIR\'s recorded row')
    ap.add_argument('--limit', type=int, metavar='N', help='run only indices < N (finish later with --resume)')
    ap.add_argument('--set', action='append', default=[], metavar='PATH=VALUE',
                    help='override a dotted path for every run (YAML value), e.g. --set duration=4; '
                         'changes the spec digest, so use a new --out')
    ap.add_argument('--list', action='store_true', help='print the runs (index, seed, parameters) and exit')
    ap.add_argument('--format', choices=('parquet', 'csv'), default=None,
                    help='results file format (default: parquet when pyarrow is installed)')
    ap.add_argument('--no-plots', action='store_true', help='skip figures and summary')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap


def _last_line(runs: int, failed: int, wall_s: float) -> str:
    return f'runs={runs} failed={failed} wall_s={wall_s:.3f}'


def _only(spec, args) -> int:
    from flap_tools.sweep.runfn import execute_run

    t0 = time.perf_counter()
    keep = str(Path(args.out) / 'only') if args.out else None
    run = spec.run(args.only, keep_bag_dir=keep)
    row = execute_run(run)
    for k, v in row.items():
        print(f'{k}: {v}')
    if args.out and Path(args.out).is_dir():
        recorded = {r['index']: r for r in read_results(args.out, spec)}.get(args.only)
        if recorded is None:
            print(f'no recorded row for run {args.only} in {args.out}')
        else:
            diffs = []
            for k in ('seed', 'status', *[p.path for p in spec.parameters], *spec.metrics):
                a, b = recorded.get(k), row.get(k)
                same = (a == b) or (isinstance(a, float) and isinstance(b, float)
                                    and (math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
                                         or (math.isnan(a) and math.isnan(b))))
                if not same:
                    diffs.append(f'{k}: recorded {a!r}, now {b!r}')
            print('matches the recorded row' if not diffs else 'differs from the recorded row: ' + '; '.join(diffs))
    print(_last_line(1, int(row['status'] != 'ok'), time.perf_counter() - t0))
    return 0


def _sigterm_as_interrupt():
    """SIGTERM stops a sweep like Ctrl-C: finished runs are saved, workers stopped, table written.
    Returns the previous handler (restored when main returns), None off the main thread."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt(f'signal {signum}')

    return signal.signal(signal.SIGTERM, handler)


def _overrides(items: list[str]) -> dict:
    import yaml

    out = {}
    for item in items:
        path, eq, value = item.partition('=')
        if not eq or not path:
            raise SystemExit(f'flap sweep: --set {item!r}: expected PATH=VALUE, e.g. --set duration=4')
        out[path.strip()] = yaml.safe_load(value)
    return out


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    ensure_local_dds()
    previous = _sigterm_as_interrupt()
    try:
        return _main(args)
    finally:
        if previous is not None:
            import signal

            signal.signal(signal.SIGTERM, previous)


def _main(args) -> int:
    try:
        spec = load_spec(args.spec, _overrides(args.set))
    except ConfigError as exc:
        print(f'flap sweep: {exc}', file=sys.stderr)
        return 2
    if args.list:
        print(f'{spec.name}: {spec.n_runs} runs ({spec.n_points} points x {spec.draws} draws), seed {spec.seed}')
        for i in range(spec.n_runs if args.limit is None else min(args.limit, spec.n_runs)):
            r = spec.run(i)
            print(f'{i}\tseed={r.seed}\t' + '\t'.join(f'{k}={v}' for k, v in r.params.items()))
        return 0
    try:
        if args.only is not None:
            return _only(spec, args)
    except ConfigError as exc:
        print(f'flap sweep: {exc}', file=sys.stderr)
        return 2
    if not args.out:
        print('flap sweep: --out DIR is required. Fix: name an output folder, e.g. --out out/'
              f'{spec.name}', file=sys.stderr)
        return 2
    kind = args.executor or ('dask' if args.address else 'local')
    indices = None if args.limit is None else range(min(args.limit, spec.n_runs))
    from flap_tools.sweep.driver import run_sweep

    t0 = time.perf_counter()
    try:
        executor = make_executor(kind, args.address, args.workers, args.connect_timeout_s)
    except (RuntimeError, OSError, ValueError) as exc:
        print(f'flap sweep: cannot start the {kind} executor: {exc}', file=sys.stderr)
        return 2
    interrupted = False
    outcome = None
    try:
        with executor:
            print(f'{spec.name}: {spec.n_runs} runs on {executor.describe()} -> {args.out}', file=sys.stderr)
            outcome = run_sweep(spec, args.out, executor, resume=args.resume, keep_bags=args.keep_bags,
                                progress=not args.no_progress, fmt=args.format, indices=indices)
    except ResultsError as exc:
        print(f'flap sweep: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        interrupted = True
        print('flap sweep: interrupted; finished runs are saved, continue with --resume', file=sys.stderr)
    rows = read_results(args.out, spec)
    if not args.no_plots and rows:
        from flap_tools.sweep.plots import make_plots, summary_markdown

        plots = make_plots(rows, spec, args.out)
        text = summary_markdown(rows, spec, plots, args.out)
        (Path(args.out) / 'summary.md').write_text(text)
        print(text)
    wall = time.perf_counter() - t0
    if outcome is None:
        # Interrupted: count what this invocation managed to record is unknown per-run; report totals.
        print(_last_line(len(rows), sum(r['status'] != 'ok' for r in rows), wall))
        return 130 if interrupted else 1
    print(f'results: {outcome.results_path} ({outcome.total_rows}/{spec.n_runs} runs recorded, '
          f'{outcome.total_failed} not ok; {outcome.skipped} already there)')
    print(_last_line(outcome.runs, outcome.failed, wall))
    return 0


if __name__ == '__main__':
    sys.exit(main())
