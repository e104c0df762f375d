"""`flap warmup`: compile the numba kernels once, so the first flight starts at once.

The simulator's kinematics and blade-element kernels and the controllers' tracker are compiled with
numba's `cache=True`: the machine code is cached beside the sources (__pycache__) on first use. A fresh
checkout pays that compile (tens of seconds) before its first step; `make` runs this command when it sets
up .venv, so `make demo`, `flap run` and the nodes start from the cache. It flies the closed-loop hover
scenario for a few control ticks in the embedded runner (no bag), which calls every compiled function,
then steps a batch of two robots (flap_sim.batch, the compiled loop over robots).

    flap warmup [--scenario hover] [--duration 0.05]
"""
from __future__ import annotations

import argparse
import sys
import time


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap warmup', description=__doc__.split('\n\n')[0])
    ap.add_argument('--scenario', default='hover', help='scenario to fly briefly (default: hover, closed loop)')
    ap.add_argument('--duration', type=float, default=0.05, help='simulated seconds (default 0.05)')
    args = ap.parse_args(argv)
    print('flap warmup: compiling the numba kernels (cached beside the sources; once per checkout, '
          'up to a minute) ...', flush=True)
    t0 = time.perf_counter()
    from flap_tools.runner import run_scenario
    run_scenario(args.scenario, out_dir=None, seed=1, duration_s=args.duration)
    from flap_sim.batch import BatchSimulator
    batch = BatchSimulator.from_scenario(args.scenario, n=2)
    batch.run(2)
    batch.replace(1, batch.sims[1])          # compiles the typed List's item write too
    print(f'flap warmup: ready ({time.perf_counter() - t0:.1f} s)', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
