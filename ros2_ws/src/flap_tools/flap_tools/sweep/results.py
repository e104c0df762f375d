"""Sweep results: one row per run, kept safe while the sweep runs, resumable.

Layout of an output folder DIR:
- DIR/results.parquet (pyarrow) or DIR/results.csv (when pyarrow is missing): one row per run,
  columns index, seed, status ('ok' | 'failed' | 'diverged'), reason, wall_s, sim_time_s, end_reason,
  window_start_s, window_end_s (the metrics' steady-state window, s from the bag's start), bag, then the swept parameters (named by their dotted path) and the metrics. Rewritten atomically
  (temporary file + rename) every `flush_every` runs or `flush_s` seconds and at the end, so a reader
  never sees a half-written file.
- DIR/results.jsonl: the journal. Each finished run is appended as one JSON line and fsynced before
  the sweep moves on, so a killed sweep loses no finished run even between two table rewrites; a torn
  last line (kill mid-write) is ignored. `--resume` reads journal and table and runs what is missing.
- DIR/sweep.json: spec name, digest, number of runs, spec path; resume refuses a changed spec.
"""
from __future__ import annotations

import csv
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Iterable

from flap_tools.sweep.spec import SweepSpec

STATUS_OK, STATUS_FAILED, STATUS_DIVERGED = 'ok', 'failed', 'diverged'
BASE_COLUMNS = (('index', int), ('seed', int), ('status', str), ('reason', str), ('wall_s', float),
                ('sim_time_s', float), ('end_reason', str), ('window_start_s', float), ('window_end_s', float),
                ('bag', str))
JOURNAL, META, PARQUET, CSV = 'results.jsonl', 'sweep.json', 'results.parquet', 'results.csv'


class ResultsError(RuntimeError):
    """The output folder does not fit the request (existing results without --resume, changed spec)."""


def have_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def columns_for(spec: SweepSpec) -> list[tuple[str, type]]:
    """(name, python type) of every results column, in order."""
    cols = list(BASE_COLUMNS)
    for p in spec.parameters:
        if p.numeric:
            t = float
        elif p.values and all(isinstance(v, bool) for v in p.values):
            t = bool
        else:
            t = str
        cols.append((p.path, t))
    cols += [(m, float) for m in spec.metrics]
    return cols


def _coerce(value: Any, t: type) -> Any:
    if value is None:
        return '' if t is str else (math.nan if t is float else None)
    if t is float:
        try:
            return float(value)
        except (TypeError, ValueError):
            return math.nan
    if t is int:
        return int(value)
    if t is bool:
        return value if isinstance(value, bool) else str(value).lower() == 'true'
    return str(value)


class ResultsStore:
    """Rows of one sweep's output folder; add() as runs finish, close() at the end."""

    def __init__(self, out_dir: str | os.PathLike, spec: SweepSpec, resume: bool = False,
                 fmt: str | None = None, flush_every: int = 5, flush_s: float = 10.0):
        self.dir = Path(out_dir)
        self.spec = spec
        self.columns = columns_for(spec)
        self.fmt = fmt or ('parquet' if have_pyarrow() else 'csv')
        if self.fmt not in ('parquet', 'csv'):
            raise ValueError(f'fmt must be parquet or csv, got {fmt!r}')
        self.flush_every, self.flush_s = flush_every, flush_s
        self.rows: dict[int, dict] = {}
        self._dirty = 0
        self._last_flush = time.monotonic()
        self.dir.mkdir(parents=True, exist_ok=True)
        meta_path = self.dir / META
        existing = read_rows(self.dir)
        if existing and not resume:
            raise ResultsError(f'{self.dir} already holds {len(existing)} results. Fix: pass --resume to '
                               f'run only what is missing, or choose another --out')
        if meta_path.is_file():
            meta = json.loads(meta_path.read_text())
            if resume and meta.get('digest') != spec.digest:
                raise ResultsError(f'{self.dir} was started with a different spec or base scenario '
                                   f'(digest {meta.get("digest")} != {spec.digest}): resuming would mix two '
                                   f'sweeps. Fix: use a new --out, or restore the spec it was started with')
        meta_path.write_text(json.dumps({'name': spec.name, 'digest': spec.digest, 'n_runs': spec.n_runs,
                                         'spec': spec.source, 'seed': spec.seed}, indent=1))
        for r in existing:
            self.rows[int(r['index'])] = self._normalise(r)
        self._journal = open(self.dir / JOURNAL, 'a', encoding='utf-8')

    @property
    def path(self) -> Path:
        return self.dir / (PARQUET if self.fmt == 'parquet' else CSV)

    def done(self) -> set[int]:
        """Indices already recorded (any status: a failed run is a result too)."""
        return set(self.rows)

    def _normalise(self, row: dict) -> dict:
        return {name: _coerce(row.get(name), t) for name, t in self.columns}

    def add(self, row: dict) -> None:
        """Record one finished run: journal line (fsynced) now, table rewrite every few runs."""
        row = self._normalise(row)
        self._journal.write(json.dumps(row, default=str) + '\n')
        self._journal.flush()
        os.fsync(self._journal.fileno())
        self.rows[row['index']] = row
        self._dirty += 1
        if self._dirty >= self.flush_every or time.monotonic() - self._last_flush >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        """Rewrite the results table atomically from every row so far."""
        rows = [self.rows[k] for k in sorted(self.rows)]
        tmp = self.path.with_name('.' + self.path.name + '.tmp')
        if self.fmt == 'parquet':
            import pyarrow as pa
            import pyarrow.parquet as pq

            pa_types = {int: pa.int64(), float: pa.float64(), str: pa.string(), bool: pa.bool_()}
            schema = pa.schema([(n, pa_types[t]) for n, t in self.columns])
            table = pa.Table.from_pylist(rows, schema=schema)
            table = table.replace_schema_metadata({'flap_sweep': json.dumps(
                {'name': self.spec.name, 'digest': self.spec.digest, 'n_runs': self.spec.n_runs})})
            pq.write_table(table, tmp)
        else:
            with open(tmp, 'w', newline='', encoding='utf-8') as fh:
                w = csv.DictWriter(fh, fieldnames=[n for n, _ in self.columns])
                w.writeheader()
                for r in rows:
                    w.writerow({k: ('' if v is None else v) for k, v in r.items()})
        os.replace(tmp, self.path)
        self._dirty = 0
        self._last_flush = time.monotonic()

    def close(self) -> None:
        self.flush()
        self._journal.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _read_journal(path: Path) -> list[dict]:
    rows = []
    if not path.is_file():
        return rows
    with open(path, encoding='utf-8') as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue  # a torn last line from a killed sweep: that run is simply re-run
    return rows


def _read_table(d: Path) -> list[dict]:
    if (d / PARQUET).is_file() and have_pyarrow():
        import pyarrow.parquet as pq

        return pq.read_table(d / PARQUET).to_pylist()
    if (d / CSV).is_file():
        with open(d / CSV, newline='', encoding='utf-8') as fh:
            return [{k: (None if v == '' else v) for k, v in r.items()} for r in csv.DictReader(fh)]
    return []


def read_rows(out_dir: str | os.PathLike) -> list[dict]:
    """Every recorded row of a sweep folder (table and journal merged, one per index), by index."""
    d = Path(out_dir)
    merged: dict[int, dict] = {}
    for r in _read_table(d) + _read_journal(d / JOURNAL):
        merged[int(r['index'])] = r
    return [merged[k] for k in sorted(merged)]


def read_results(out_dir: str | os.PathLike, spec: SweepSpec) -> list[dict]:
    """Rows with each column converted to its type (CSV strings become numbers again)."""
    cols = columns_for(spec)
    return [{n: _coerce(r.get(n), t) for n, t in cols} for r in read_rows(out_dir)]


def count(rows: Iterable[dict]) -> tuple[int, int]:
    """(runs, not ok) of rows."""
    rows = list(rows)
    return len(rows), sum(1 for r in rows if r.get('status') != STATUS_OK)
