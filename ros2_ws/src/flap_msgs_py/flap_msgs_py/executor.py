"""The executor the simulator and control nodes spin: rclpy's EventsExecutor (rclpy.experimental,
default) or its SingleThreadedExecutor (FLAP_EXECUTOR=single).

Why the EventsExecutor: rclpy's SingleThreadedExecutor rebuilds its wait set from every
subscription, timer, service and QoS event handler of the node at each spin_once, in Python (~200 us
of CPU a round): on the 1 kHz sensor topics that was most of a control node's CPU. The EventsExecutor
queues middleware events in C++ and runs callbacks as they come. Measured with the composed closed
loop in lockstep (4 s hover, recorder on, the same loaded machine, one run after the other): 5.8 s of
wall time and 9.5 CPU s of the graph against 12.1 s and 14.5 CPU s.

Its spin() does not run timers in the rclpy wheel used here, so nodes loop on spin_once(timeout),
which does (it blocks until an event or the timeout: no busy loop). It cannot take raw (serialized)
subscriptions (spin_once fails with 'SystemError: null argument'): the recorder, which subscribes raw
and takes its messages in batches itself, keeps the SingleThreadedExecutor. With the
SingleThreadedExecutor, spin() takes the messages already waiting after each round itself
(drain_subscriptions), so a burst costs one wait-set round.
"""
from __future__ import annotations

import os

SPIN_TIMEOUT_S = 0.1      # s, longest spin_once wait (shutdown is noticed within it)
DRAIN_MAX = 16            # messages taken directly after one executor round, at most: then the
                          # executor's turn again (timers, services), also when input never stops
EXECUTOR_ENV = 'FLAP_EXECUTOR'
EXECUTORS = ('single', 'events')


def executor_kind() -> str:
    """'events' (default) or 'single', from the FLAP_EXECUTOR environment variable."""
    kind = os.environ.get(EXECUTOR_ENV, 'events') or 'events'
    if kind not in EXECUTORS:
        from .errors import UserError
        raise UserError(f'environment variable {EXECUTOR_ENV}={kind!r}: not one of {EXECUTORS}. '
                        f'Fix: unset it (events) or set it to single')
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
                drain_subscriptions(node.subscriptions, DRAIN_MAX)
    finally:
        executor.shutdown()


def drain_subscriptions(subscriptions, max_messages: int = 0) -> int:
    """Take and dispatch the messages waiting on these subscriptions, in the order the
    SingleThreadedExecutor would: passes over the subscriptions in their order, one message from each
    per pass, until a pass finds none or max_messages (> 0) were dispatched. Returns the number
    dispatched.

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
        n += taken
        if not taken or (max_messages > 0 and n >= max_messages):
            return n
