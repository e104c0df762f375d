"""`flap bag info PATH` / `flap bag recover PATH`: a `ros2 bag info`-like summary and repair."""
from __future__ import annotations

import os
import sys

from .reader import open_bag
from .recover import recover_bag
from .types import BagError


def info_text(path: str | os.PathLike) -> str:
    """A `ros2 bag info`-like summary of a bag (reads the file when it has no summary)."""
    reader = open_bag(path)
    topics = reader.topic_info()
    counts = {n: t.message_count for n, t in topics.items()}
    if reader.complete:
        from mcap.reader import make_reader
        with open(reader.path, 'rb') as f:
            stats = make_reader(f).get_summary().statistics
        start, end, total = stats.message_start_time, stats.message_end_time, stats.message_count
    else:
        counts, start, end = {}, None, None
        for topic, _, t_ns, _ in reader.raw_messages():
            counts[topic] = counts.get(topic, 0) + 1
            start = t_ns if start is None else min(start, t_ns)
            end = t_ns if end is None else max(end, t_ns)
        total = sum(counts.values())
    state = 'complete' if reader.complete else 'INCOMPLETE (writer killed; readable up to its last chunk; flap bag recover)'
    lines = [f'Files:        {reader.path}', f'State:        {state}',
             f'Messages:     {total}',
             f'Duration:     {((end - start) / 1e9) if total else 0.0:.3f} s',
             f'Start:        {start if total else 0} ns',
             f'Metadata:     {"metadata.yaml" if reader.metadata else "none"}', 'Topics:']
    width = max((len(n) for n in topics), default=0)
    for name, t in topics.items():
        rel = ','.join(sorted({q.get('reliability', '?') for q in t.offered_qos_profiles})) or '?'
        lines.append(f'  {name:<{width}}  {t.type}  {counts.get(name, 0)} msgs  ({rel})')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """`flap bag info PATH` / `flap bag recover PATH`."""
    import argparse
    parser = argparse.ArgumentParser(prog='flap bag', description='inspect or repair a bag folder / .mcap')
    parser.add_argument('action', choices=('info', 'recover'))
    parser.add_argument('path')
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if ns.action == 'info':
            print(info_text(ns.path))
        else:
            done = recover_bag(ns.path)
            for line in done.report():
                print(f'flap bag recover: {line}')
            print(info_text(done.folder))
    except BagError as exc:
        print(f'flap bag: {exc}', file=sys.stderr)
        return 2
    return 0
