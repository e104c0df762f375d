"""The executor every flap node spins: rclpy's SingleThreadedExecutor, or its EventsExecutor
(rclpy.experimental) when FLAP_EXECUTOR=events.

Why the choice: the EventsExecutor is the faster of the two, but with it the hardware-in-the-loop
graph (tests/bridge/test_hil.py) sends the simulator servo commands that match none of the last
commands the controllers published (median mismatch 0.064 rad against < 0.01 with the
SingleThreadedExecutor), so it is opt-in until that is understood.

rclpy's SingleThreadedExecutor rebuilds its wait set from every subscription, timer, service and QoS
event handler of the node at each spin_once, in Python: on the 1 kHz sensor topics that was most of
a control node's CPU. The EventsExecutor queues middleware events in C++ and runs callbacks as they
come (a ping-pong round trip between two nodes of one process: ~90 us against ~2 ms). Its spin() does
not run timers in the rclpy wheel used here, so nodes loop on spin_once(timeout), which does (it
blocks until an event or the timeout: no busy loop). It cannot take raw (serialized) subscriptions
(spin_once fails with 'SystemError: null argument'): the recorder, which subscribes raw and takes
its messages in batches itself, keeps the SingleThreadedExecutor.
"""
from __future__ import annotations

import os

SPIN_TIMEOUT_S = 0.1      # s, longest spin_once wait (shutdown is noticed within it)
EXECUTOR_ENV = 'FLAP_EXECUTOR'
EXECUTORS = ('single', 'events')


def executor_kind() -> str:
    """'single' (default) or 'events', from the FLAP_EXECUTOR environment variable."""
    kind = os.environ.get(EXECUTOR_ENV, 'single') or 'single'
    if kind not in EXECUTORS:
        from .errors import UserError
        raise UserError(f'environment variable {EXECUTOR_ENV}={kind!r}: not one of {EXECUTORS}. '
                        f'Fix: unset it (single) or set it to events')
    return kind


def make_executor(*nodes):
    """The chosen executor (executor_kind) with the nodes added."""
    if executor_kind() == 'events':
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor()
    for n in nodes:
        executor.add_node(n)
    return executor


def spin(node, timeout_s: float = SPIN_TIMEOUT_S) -> None:
    """Run the node's callbacks (and timers) until its context shuts down (SIGINT/SIGTERM).

    SingleThreadedExecutor: after each executor round (which blocks until something is ready), every
    message already waiting on the node's subscriptions is taken and dispatched directly (drain), so
    a burst of messages costs one wait-set round, not one each."""
    executor = make_executor(node)
    drain = executor_kind() == 'single'
    try:
        while node.context.ok():
            executor.spin_once(timeout_sec=timeout_s)
            if drain:
                drain_subscriptions(node.subscriptions)
    finally:
        executor.shutdown()


def drain_subscriptions(subscriptions) -> int:
    """Take and dispatch every message waiting on these subscriptions, in the order the
    SingleThreadedExecutor would: passes over the subscriptions in their order, one message from each
    per pass, until a pass finds none. Returns the number dispatched.

    A take is a few microseconds of CPU; the executor round it replaces rebuilds the wait set from
    every entity of the node, in Python (~200 us)."""
    from rclpy.exceptions import InvalidHandle
    subs = list(subscriptions)
    n = 0
    while True:
        taken = 0
        for sub in subs:
            try:
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
            except InvalidHandle:      # destroyed meanwhile: nothing to take
                continue
            if got is None:
                continue
            taken += 1
            if sub._callback_type is sub.CallbackType.MessageOnly:
                sub.callback(got[0])
            else:
                sub.callback(*got)
        if not taken:
            return n
        n += taken
