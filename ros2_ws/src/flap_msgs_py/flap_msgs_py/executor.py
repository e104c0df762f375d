"""The executor every flap node spins: rclpy's EventsExecutor (rclpy.experimental).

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

SPIN_TIMEOUT_S = 0.1      # s, longest spin_once wait (shutdown is noticed within it)


def make_executor(*nodes):
    """An EventsExecutor with the nodes added."""
    from rclpy.experimental import EventsExecutor
    executor = EventsExecutor()
    for n in nodes:
        executor.add_node(n)
    return executor


def spin(node, timeout_s: float = SPIN_TIMEOUT_S) -> None:
    """Run the node's callbacks (and timers) until its context shuts down (SIGINT/SIGTERM)."""
    executor = make_executor(node)
    try:
        while node.context.ok():
            executor.spin_once(timeout_sec=timeout_s)
    finally:
        executor.shutdown()
