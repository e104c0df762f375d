"""What every control node shares: parameters from config/control.yaml declared as ROS parameters,
subscriptions/publications from the unit's declared topics with the contract's QoS, the conversion
of messages to the unit's records and back (flap_control.messages; a message that is no measurement,
non-finite or beyond config/control.yaml's input_limits, goes to the unit's on_bad_input), a last
guard that publishes nothing non-finite, health changes logged, clean shutdown on SIGINT/SIGTERM (each
node's `main` is wrapped in flap_msgs_py.stop.quiet_on_stop, and the heavy imports happen inside
run_unit_node, so a SIGINT while the node is still starting ends it without a traceback too).

Parameters: each key of the node's `ros__parameters` block in config/control.yaml is declared with
that value as default (nested keys as dotted names, e.g. `u_t1.K_p`), so a graph's parameter file or
`-p` overrides them; the values are then validated with flap_control.params' schema (units, ranges),
and a bad value stops the node with a message naming the parameter and the fix.
"""
from __future__ import annotations

import math
import sys
from contextlib import contextmanager
from typing import Callable

from flap_msgs_py.stop import quiet_on_stop

__all__ = ['control_process', 'declare_node_params', 'make_publisher', 'quiet_on_stop', 'run_unit_node', 'serve']

EXTRA = {'robot': 'xwing', 'task': 'hover'}   # node-level parameters outside control.yaml's schemas


def run_unit_node(node_name: str, build: Callable, extra: tuple = (), argv=None,
                  wall_timer: tuple | None = None) -> int:
    """Start rclpy, declare parameters, build the unit with build(typed params, extra_values), wire
    it, spin. Every subscription decodes its message into the topic's record (messages.from_msg; one
    that cannot be decoded goes to unit.on_bad_input) and publishes the records the handler returns
    as messages (messages.to_msg).

    wall_timer: (period_s(unit),
    handler(unit, wall_s) -> list) called on a steady (wall) clock, whatever the node's time source:
    the reference node's bound on how long a tick waits for its pose.
    """
    from flap_msgs_py import contract as C

    from .. import messages as M
    from ..limits import first_non_finite, load_input_limits
    from ..params import build_params

    from flap_msgs_py.config import ConfigError

    with control_process(node_name, argv) as node:
        try:
            params = declare_node_params(node, node_name)
        except ConfigError as exc:
            node.get_logger().fatal(str(exc))
            return 2
        from rcl_interfaces.msg import ParameterDescriptor
        for name in extra:
            node.declare_parameter(name, EXTRA[name], ParameterDescriptor(dynamic_typing=True))
        extras = {n: node.get_parameter(n).value for n in extra}
        try:
            limits = load_input_limits()
            unit = build(build_params(node_name, params), extras)
        except (ConfigError, ValueError) as exc:       # e.g. an attitude plugin that cannot be loaded
            node.get_logger().fatal(str(exc))
            return 2
        C.check_no_sim_only(node_name, unit.inputs())
        publish_msg = make_publisher(node, unit.outputs())
        log = node.get_logger()

        def publish(items):
            for topic, rec in items:
                bad = first_non_finite(rec)
                if bad is not None:
                    log.error(f'dropped a message on {topic} with a non-finite {bad} (bug: units must guard)')
                    continue
                publish_msg(topic, M.to_msg(rec))

        def receiver(topic, handler):
            def cb(msg):
                try:
                    rec = M.from_msg(topic, msg, limits)
                except ValueError as exc:
                    publish(unit.on_bad_input(topic, M.stamp_ns(msg.header), str(exc)))
                    return
                publish(handler(rec))
            return cb

        handlers = {topic: receiver(topic, h) for topic, h in unit.inputs().items()}
        for topic, cb in handlers.items():
            t = C.TOPICS_BY_NAME[topic]
            node.create_subscription(_msg_class(t.type), topic, cb, C.topic_qos(t))
        if wall_timer is not None:
            import time as _time

            from rclpy.clock import Clock, ClockType
            period_of, on_wall = wall_timer
            node.create_timer(period_of(unit), lambda: publish(on_wall(unit, _time.monotonic())),
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        log.info(f'{node_name} up: in {sorted(handlers)} out {unit.outputs()}')
        serve(node)
    return 0


@contextmanager
def control_process(node_name: str, argv=None):
    """rclpy and one node named node_name for a control process (local DDS); a stop (SIGINT/SIGTERM)
    inside the block ends it quietly, and the node and rclpy are shut down however it ends."""
    from flap_msgs_py.env import ensure_local_dds
    ensure_local_dds()
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    rclpy.init(args=argv if argv is not None else sys.argv)
    node = Node(node_name)
    try:
        yield node
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


def serve(node) -> None:
    """A wired control node's life: real-time scheduling where permitted, then its callbacks until
    shutdown."""
    from flap_msgs_py.executor import spin
    apply_scheduling(node.get_logger())
    spin(node)


def apply_scheduling(log) -> None:
    """SCHED_FIFO for this control process at config/control.yaml scheduling.realtime_priority
    (flap_msgs_py.realtime), logged; where it is not permitted the node runs on at normal priority."""
    from flap_msgs_py.config import Field, config_path, load_config
    from flap_msgs_py.realtime import apply_realtime_priority
    cfg = load_config(config_path('control.yaml'), {'scheduling': {'realtime_priority': Field(int, range=(0, 99))}},
                      allow_extra=True)['scheduling']
    done = apply_realtime_priority(cfg['realtime_priority'])
    if done.startswith('not permitted'):
        log.warning(f'scheduling: {done} (normal priority: latency grows when the CPU is short)')
    else:
        log.info(f'scheduling: {done}')


def declare_node_params(node, node_name: str, prefix: str = '') -> dict:
    """Declare the control node's parameters of config/control.yaml (as `prefix + dotted name`, its
    values the defaults) on an rclpy node; returns them validated (ConfigError names a bad one)."""
    from rcl_interfaces.msg import ParameterDescriptor

    from ..params import flatten, load_node_params, unflatten, validate_node_params
    defaults = flatten(load_node_params(node_name))
    loose = ParameterDescriptor(dynamic_typing=True)    # types are checked by the schema below
    for name, value in defaults.items():
        node.declare_parameter(prefix + name, value, loose)
    values = {n: node.get_parameter(prefix + n).value for n in defaults}
    plain = {k: (list(v) if not isinstance(v, (str, bytes, int, float, bool)) and v is not None else v)
             for k, v in values.items()}
    return validate_node_params(node_name, unflatten(plain), f'{node.get_name()} ROS parameters')


def make_publisher(node, topics) -> Callable:
    """One publisher per contract topic (its QoS); returns publish(topic, msg), which drops a
    non-finite message with an error and logs health changes of /flap/control/status."""
    from flap_msgs_py import contract as C
    pubs = {}
    for topic in topics:
        t = C.TOPICS_BY_NAME[topic]
        pubs[topic] = node.create_publisher(_msg_class(t.type), topic, C.topic_qos(t))
    log = node.get_logger()

    def publish(topic, msg):
        if _has_nan(msg):
            log.error(f'dropped a non-finite message on {topic} (bug: units must guard)')
            return
        if topic == C.CONTROL_STATUS.name:
            st = msg.status[0]
            if st.level != b'\x00':
                log.warning(f'health: {st.message}')
            else:
                log.info(f'health: {st.message}')
        pubs[topic].publish(msg)
    return publish


def _has_nan(msg) -> bool:
    pos = getattr(msg, 'position', None)
    if pos is not None and not all(math.isfinite(v) for v in pos):
        return True
    vec = getattr(msg, 'vector', None)
    if vec is not None and not (math.isfinite(vec.x) and math.isfinite(vec.y) and math.isfinite(vec.z)):
        return True
    return False


def _msg_class(type_name: str):
    import importlib
    pkg, _, cls = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), cls)
