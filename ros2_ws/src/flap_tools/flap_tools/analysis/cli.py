"""`flap analyze RUN [--window T0,T1] [--json FILE] [--out DIR] [--no-plots] [--no-progress]`.

RUN: a bag folder or an .mcap file (from the ROS graph's recorder, the embedded runner, `ros2 bag
record -s mcap`, or `flap import`). Prints the metrics, writes metrics.json, one PNG per plot and
report.md / report.html into DIR (default: RUN's folder /analysis). --json FILE also writes the
metrics there. A malformed or truncated MCAP gives a clear error (exit 2); a file cut by kill -9 is
analysed up to its last complete chunk (said in the output). Each stage (reading, metrics, each
plot, report) is announced on stderr with the seconds since the start, unless --no-progress.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def parse_window(text: str | None):
    """'T0,T1' (s from the first message) -> [T0, T1]; None passes through."""
    if text is None:
        return None
    try:
        t0, t1 = (float(x) for x in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'--window {text!r}: expected two numbers T0,T1 in seconds, e.g. 2,12') from None
    if not t1 > t0:
        raise argparse.ArgumentTypeError(f'--window {text!r}: T1 must be after T0')
    return [t0, t1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap analyze', description='MCAP log -> metrics, plots, report')
    ap.add_argument('run', help='bag folder or .mcap file')
    ap.add_argument('--window', type=parse_window, default=None,
                    help='steady-state window T0,T1 in s from the first message (default: automatic after settling)')
    ap.add_argument('--json', default=None, help='also write the metrics as JSON to this file')
    ap.add_argument('--out', default=None, help='output folder (default: RUN folder/analysis)')
    ap.add_argument('--no-plots', action='store_true', help='metrics only')
    ap.add_argument('--no-progress', action='store_true', help='no stage lines on stderr')
    args = ap.parse_args(argv)
    from flap_msgs_py.bag import BagError

    from flap_tools.analysis.report import analyze_run, text_summary
    t0 = time.monotonic()

    def progress(text: str) -> None:
        print(f'flap analyze: [{time.monotonic() - t0:5.1f} s] {text}', file=sys.stderr, flush=True)
    try:
        res = analyze_run(args.run, args.out, window=args.window, plots=not args.no_plots,
                          progress=None if args.no_progress else progress)
    except (BagError, FileNotFoundError, ValueError) as exc:
        print(f'flap analyze: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    m = res['metrics']
    print(text_summary(m))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(m, indent=2) + '\n')
    print(f"wrote {res['out_dir']}/metrics.json" + (f", {len(res['pngs'])} plots, {res['report']['html']}"
                                                   if res['report'] else ''))
    for k, why in res['skipped'].items():
        print(f'  plot {k} not made: {why}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
