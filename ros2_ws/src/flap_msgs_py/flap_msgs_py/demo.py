"""`make demo` / `flap demo`: the main job.

Until the simulator and controllers land, this starts the talker and the recorder through
`flap launch` and says so. It is replaced by the closed-loop demo (control issue).
"""
from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print('flap demo: the simulator and controllers are not built yet; nothing to fly.', file=sys.stderr)
    return 1
