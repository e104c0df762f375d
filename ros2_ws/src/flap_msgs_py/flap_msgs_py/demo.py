"""`make demo` / `flap demo` (interim, owned by the simulator until the control issue replaces it):
sim_node plus the recorder through `flap launch` (config/graphs/sim.yaml) on an open-loop scenario
for a few seconds, then a summary of what was recorded (topics, counts, rates)."""
from __future__ import annotations

import argparse
import sys
from datetime import datetime, timezone
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap demo')
    ap.add_argument('--scenario', default='hover_open_loop')
    ap.add_argument('--duration', type=float, default=2.0, help='simulated seconds')
    ap.add_argument('--out', default=None, help='bag folder (default runs/demo_<UTC time>)')
    args = ap.parse_args(argv)
    from flap_msgs_py.bag import open_bag
    from flap_msgs_py.launcher import main as launch
    out = Path(args.out or f'runs/demo_{datetime.now(timezone.utc).strftime("%Y_%m_%d-%H_%M_%S")}').resolve()
    code = launch(['sim', f'scenario:={args.scenario}', f'duration_s:={args.duration}', '--record', str(out)])
    if code != 0 or not (out / 'metadata.yaml').exists():
        print(f'flap demo: the run failed (exit code {code})', file=sys.stderr)
        return code or 1
    reader = open_bag(out)
    counts = reader.count()
    types = reader.topics()
    span = {}
    for topic, t, _msg in reader.messages():
        lo, hi = span.get(topic, (t, t))
        span[topic] = (min(lo, t), max(hi, t))
    print(f'\nflap demo: {args.scenario}, {args.duration:g} s simulated, bag {out}')
    print(f'{"topic":<36} {"type":<38} {"count":>7} {"rate Hz":>8}')
    for topic in sorted(counts):
        lo, hi = span.get(topic, (0, 0))
        rate = (counts[topic] - 1) / ((hi - lo) * 1e-9) if hi > lo else 0.0
        print(f'{topic:<36} {types[topic]:<38} {counts[topic]:>7} {rate:>8.1f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
