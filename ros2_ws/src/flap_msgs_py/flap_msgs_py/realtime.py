"""Real-time scheduling of a node process (SCHED_FIFO), where the system permits it.

Used by bridge_node (config/bridge.yaml serial.realtime_priority), sim_node in realtime pacing
(config/sim.yaml sim.node.realtime_priority) and the control nodes (config/control.yaml
scheduling.realtime_priority). On a machine whose cores are shared, the fair scheduler gives these
latency-bound processes their turn only after everyone else's: measured with `flap bench ros`
(composed, half-length runs, the same loaded 2-core machine, one after the other), the whole graph
under SCHED_FIFO 5 against normal scheduling: tick latency p99 2.2-2.5 ms against 5.4-6.0 ms, command
gap p99 11 ms against 15-16 ms, lockstep x1.98 against x1.62. A process that cannot get it (no
CAP_SYS_NICE, no rtprio limit) runs on at normal priority and says so.
"""
from __future__ import annotations

import os
import threading


def apply_realtime_priority(priority: int) -> str:
    """Put every thread of this process (and, by inheritance, the threads it creates later) under
    SCHED_FIFO at `priority` (1..99; 0 = leave the scheduling alone). Returns what was done, for the
    status: 'SCHED_FIFO <p> (<n> threads)', 'off', or 'not permitted: ...' (no CAP_SYS_NICE and no
    rtprio limit: nothing is changed). No SCHED_RESET_ON_FORK: with it, the threads started later
    (TX, executor) would not inherit the policy.

    Why the whole process: CPython threads share one interpreter lock, so a real-time TX thread alone
    waits for the lock whenever a normal-priority thread holding it is waiting for a CPU (measured:
    TX gaps of 340 ms with only the TX thread real-time, 22 ms with the whole process)."""
    if priority <= 0:
        return 'off'
    policy = os.SCHED_FIFO
    tids = sorted(int(t) for t in os.listdir('/proc/self/task'))
    own = threading.get_native_id()
    done = 0
    for tid in [own] + [t for t in tids if t != own]:
        try:
            os.sched_setscheduler(tid, policy, os.sched_param(priority))
            done += 1
        except PermissionError as exc:
            if done == 0:
                return f'not permitted: {exc.strerror} (needs CAP_SYS_NICE or an rtprio limit >= {priority})'
        except (ProcessLookupError, OSError):
            pass                                  # a thread that ended meanwhile
    return f'SCHED_FIFO {priority} ({done} threads)'
