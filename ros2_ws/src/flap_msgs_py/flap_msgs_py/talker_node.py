"""talker: a small publisher node for tests and the interim demo.

    ros2 run flap_msgs_py talker --ros-args -p topic:=/chatter -p type:=string -p rate_hz:=50.0 -p count:=100

Publishes `count` messages at `rate_hz` on `topic`, then exits 0 (so a graph can mark it
`end_of_run: true`). type:
- `string`: std_msgs/String with data "<prefix> <i>" (i = 0, 1, ...);
- `pose`: geometry_msgs/PoseStamped in frame `world`, position (i * step_m, 0, 0) m, yaw i * step_rad
  about z, stamped with the node clock;
- `clock`: rosgraph_msgs/Clock with clock = clock_start_s + i / rate_hz (a stand-in simulation clock
  running at wall speed; publish it on /clock with qos: clock).
qos: a contract QoS class ('sensor' = best effort, 'reliable'). wait_for_subscribers: before
publishing, wait (at most wait_timeout_s) until this many subscriptions match, so a recorder started
at the same time sees message 0. start_delay_s delays the publisher's creation. count = 0 publishes
until SIGINT/SIGTERM.
"""
from __future__ import annotations

import math
import signal
import sys
import time

from .conversions import ns_to_stamp
from .env import ensure_local_dds
from .stop import quiet_on_stop

PARAMETERS = {
    'topic': '/chatter',
    'type': 'string',             # 'string' | 'pose'
    'prefix': 'hello',
    'rate_hz': 20.0,              # Hz
    'count': 20,                  # messages; 0 = until stopped
    'qos': 'reliable',            # contract QoS class
    'step_m': 0.01,               # m per message along x (pose)
    'step_rad': 0.01,             # rad per message about z (pose)
    'wait_for_subscribers': 0,    # matched subscriptions to wait for before publishing
    'wait_timeout_s': 10.0,       # s
    'start_delay_s': 0.0,         # s, wait before creating the publisher
    'match_settle_s': 0.0,        # s, wait after the subscribers matched here: discovery is asymmetric, the
                                  # subscriber may match this publisher later (best effort loses what comes first)
    'clock_start_s': 1.0,         # s, first simulated time (clock)
    'exit_code': 0,               # exit status after the last message (tests use non-zero for a crash)
}
TYPES = ('string', 'pose', 'clock')


def make_message(kind: str, i: int, p: dict, stamp_ns: int):
    """Message number i of the talker's pattern."""
    if kind == 'string':
        from std_msgs.msg import String
        return String(data=f'{p["prefix"]} {i}')
    if kind == 'clock':
        from rosgraph_msgs.msg import Clock

        from .conversions import seconds_to_ns
        return Clock(clock=ns_to_stamp(seconds_to_ns(p['clock_start_s']) + round(i * 1e9 / p['rate_hz'])))
    from geometry_msgs.msg import PoseStamped

    from .contract import FRAME_WORLD
    msg = PoseStamped()
    msg.header.frame_id = FRAME_WORLD
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.pose.position.x = i * p['step_m']
    half = 0.5 * i * p['step_rad']
    msg.pose.orientation.z = math.sin(half)
    msg.pose.orientation.w = math.cos(half)
    return msg


@quiet_on_stop
def main(args: list[str] | None = None) -> int:
    ensure_local_dds()
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from .contract import qos_profile

    rclpy.init(args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO)
    stop = {'flag': False}

    def _on_signal(signum, _frame):
        stop['flag'] = True

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    node = Node('talker')
    try:
        p = {k: node.declare_parameter(k, v).value for k, v in PARAMETERS.items()}
        if p['type'] not in TYPES:
            print(f'talker: parameter type={p["type"]!r}: expected one of {TYPES}', file=sys.stderr)
            return 2
        if p['rate_hz'] <= 0:
            print(f'talker: parameter rate_hz={p["rate_hz"]}: expected > 0 Hz', file=sys.stderr)
            return 2
        from geometry_msgs.msg import PoseStamped
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String
        msg_type = {'string': String, 'pose': PoseStamped, 'clock': Clock}[p['type']]
        start = time.monotonic() + p['start_delay_s']
        while time.monotonic() < start and not stop['flag']:
            time.sleep(0.02)
        pub = node.create_publisher(msg_type, p['topic'],
                                    qos_profile(p['qos']))
        deadline = time.monotonic() + p['wait_timeout_s']
        while (pub.get_subscription_count() < p['wait_for_subscribers'] and time.monotonic() < deadline
               and not stop['flag']):
            rclpy.spin_once(node, timeout_sec=0.05)
        if pub.get_subscription_count() < p['wait_for_subscribers']:
            node.get_logger().warning(f'{p["topic"]}: only {pub.get_subscription_count()} of '
                                      f'{p["wait_for_subscribers"]} subscribers after {p["wait_timeout_s"]} s')
        settle = time.monotonic() + p['match_settle_s']
        while time.monotonic() < settle and not stop['flag']:
            rclpy.spin_once(node, timeout_sec=0.02)
        period_s = 1.0 / p['rate_hz']
        i = 0
        t_next = time.monotonic()
        while not stop['flag'] and (p['count'] == 0 or i < p['count']):
            pub.publish(make_message(p['type'], i, p, node.get_clock().now().nanoseconds))
            i += 1
            t_next += period_s
            while not stop['flag']:
                left = t_next - time.monotonic()
                if left <= 0:
                    break
                rclpy.spin_once(node, timeout_sec=min(left, 0.05))
        node.get_logger().info(f'published {i} messages on {p["topic"]}')
        # Give reliable deliveries a moment before the process (and its writer) disappears.
        end = time.monotonic() + min(0.2, 4 * period_s)
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.02)
        return int(p['exit_code'])
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == '__main__':
    sys.exit(main())
