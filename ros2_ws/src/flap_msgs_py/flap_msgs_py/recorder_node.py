"""recorder_node: records every topic of the graph into a ROS 2 bag folder (MCAP + metadata.yaml).

    ros2 run flap_bridge recorder_node --ros-args -p output_dir:=runs/hover
    flap launch GRAPH.yaml --record runs/hover        # the launcher adds this node by default

Every `discovery_period_s` it lists the graph's topics and subscribes to each new one (matching
include_regex, not exclude_regex) as raw CDR bytes, with a QoS every publisher can serve: best effort
if any publisher offers best effort (else reliable), durability volatile, keep last `queue_depth`.
With presubscribe_contract it subscribes to the contract's topics (flap_msgs_py.contract, with their
QoS class) at start, so their first messages are not lost to discovery; a later best-effort
publisher or a different type on such a topic makes it resubscribe.
Messages go through `flap_msgs_py.bag.BagWriter` unchanged, with the publishers' offered QoS
profiles in the channel metadata.

Time: the log time of a message is the node clock at receipt (`ros2 bag record` does the same;
with use_sim_time it is simulation time from /clock, so ROS-graph bags and the embedded runner's
bags share one time base; messages received before the first /clock are logged at 0). The receive
time works for every type, headerless ones too, and is what replays in order. The publisher's source
timestamp (wall clock) is kept as the MCAP publish time.

SIGINT / SIGTERM: the node keeps receiving for `drain_s` (messages already in flight), then closes
the bag (summary, statistics, metadata.yaml) and exits 0. SIGKILL loses at most the open chunk
(`chunk_period_s` of data). Parameters and their units: config/recorder.yaml.
"""
from __future__ import annotations

import re
import signal
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from flap_msgs_py.cdr import encoders as cdr
from flap_msgs_py.command_merge import CommandMerger
from flap_msgs_py.config import ConfigError, Field, config_path, ros_parameters, validate
from flap_msgs_py.contract import ACTUATOR_COMMAND, ACTUATOR_COMMAND_MERGED, ALL_TOPICS
from flap_msgs_py.conversions import joint_state_to_dict, stamp_to_ns
from flap_msgs_py.env import ensure_local_dds
from flap_msgs_py.stop import quiet_on_stop

NODE_NAME = 'recorder'
DRAIN_BATCH = 2000        # messages taken before the timers get a turn
CONFIG_FILE = 'recorder.yaml'

SCHEMA = {
    'output_dir': Field(str, doc="bag folder; '' -> runs/record_<UTC date-time>"),
    'bag_name': Field(str, doc="file stem; '' -> the folder's name"),
    'discovery_period_s': Field(float, unit='s', range=(0.01, 60.0)),
    'include_regex': Field(str),
    'exclude_regex': Field(str),
    'queue_depth': Field(int, range=(1, 100000)),
    'chunk_period_s': Field(float, unit='s', range=(0.01, 60.0)),
    'chunk_size_bytes': Field(int, range=(1024, 1 << 30)),
    'batch_period_s': Field(float, unit='s', range=(0.0, 1.0)),
    'drain_s': Field(float, unit='s', range=(0.0, 10.0)),
    'presubscribe_contract': Field(bool),
    'run_metadata': Field(str, default='', doc="what flew (YAML mapping, flap_msgs_py.run_metadata); '' = none"),
    'merge_commands': Field(bool, default=True, doc='also write /flap/actuators/command_merged'),
    'merge_max_open_ticks': Field(int, range=(1, 100000), default=50),
}


def default_parameters() -> dict:
    """The recorder's parameters from config/recorder.yaml, checked against SCHEMA."""
    path = config_path(CONFIG_FILE)
    return validate(ros_parameters(path, NODE_NAME), SCHEMA, source=str(path))


def _compile(pattern: str, key: str):
    try:
        return re.compile(pattern) if pattern else None
    except re.error as exc:
        raise ConfigError(f'recorder parameter {key!r}: invalid regular expression {pattern!r} ({exc}). '
                          f'Fix: give a Python regex, or "" for none') from None


def _run_metadata(text: str) -> dict | None:
    """The run_metadata parameter (a YAML mapping, or the path of a YAML file holding one) as a dict."""
    import yaml
    if not text.strip():
        return None
    if '\n' not in text and Path(text).is_file():
        text = Path(text).read_text(encoding='utf-8')
    try:
        meta = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f'recorder parameter run_metadata: not valid YAML ({exc}). Fix: give a YAML mapping') from None
    if not isinstance(meta, dict):
        raise ConfigError('recorder parameter run_metadata: expected a YAML mapping (key: value)')
    return meta


def run(args: list[str] | None = None) -> int:
    """Spin the recorder until SIGINT/SIGTERM; returns the exit code."""
    ensure_local_dds()
    import rclpy
    from rclpy.clock import Clock, ClockType
    from rclpy.exceptions import InvalidHandle
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    from flap_msgs_py.bag import BagError, BagWriter, message_class, message_definition

    defaults = default_parameters()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = {'signal': None}

    def _on_signal(signum, _frame):
        stop['signal'] = signum

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)

    class Recorder(Node):
        def __init__(self):
            super().__init__(NODE_NAME)
            for key, value in defaults.items():
                self.declare_parameter(key, value)
            raw = {k: self.get_parameter(k).value for k in defaults}
            p = validate(raw, SCHEMA, source=f'node {self.get_name()} parameters')
            self._include = _compile(p['include_regex'], 'include_regex')
            self._exclude = _compile(p['exclude_regex'], 'exclude_regex')
            self._depth = p['queue_depth']
            meta = _run_metadata(p['run_metadata'])
            folder = p['output_dir'] or str(Path('runs') / datetime.now(timezone.utc).strftime('record_%Y_%m_%d-%H_%M_%S'))
            self.writer = BagWriter(folder, p['bag_name'] or None, chunk_size_bytes=p['chunk_size_bytes'],
                                    chunk_period_s=p['chunk_period_s'],
                                    custom_data={'recorder_node': self.get_fully_qualified_name()},
                                    run_metadata=meta)
            self.get_logger().info(f'recording to {self.writer.path}')
            self._subs: dict[str, object] = {}
            self._skipped: set[str] = set()
            self._reliable: dict[str, bool] = {}
            self._latched: dict[str, bool] = {}
            self._types: dict[str, str] = {}
            self.drain_s = p['drain_s']
            self.merger = CommandMerger(max_open=p['merge_max_open_ticks']) if p['merge_commands'] else None
            self.batch_period_s = p['batch_period_s']
            # Wall-clock timers: under use_sim_time a node timer would stand still until /clock runs.
            wall = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(p['discovery_period_s'], self.discover, clock=wall)
            self.create_timer(p['chunk_period_s'] / 2.0, self.writer.flush_if_due, clock=wall)
            if p['presubscribe_contract']:
                self.presubscribe()
            self.discover()

        def _wanted(self, topic: str) -> bool:
            if self._include is not None and not self._include.search(topic):
                return False
            return not (self._exclude is not None and self._exclude.search(topic))

        def presubscribe(self) -> None:
            """Subscribe to the contract's topics before they are discovered (no first messages lost)."""
            for t in ALL_TOPICS:
                if self._wanted(t.name) and t.name not in self._subs:
                    self._subscribe(t.name, t.type, best_effort=t.qos == 'sensor', why='contract topic',
                                    transient_local=t.qos == 'latched')

        def discover(self) -> None:
            for topic, types in self.get_topic_names_and_types():
                if topic in self._skipped or not self._wanted(topic):
                    continue
                pubs = self.get_publishers_info_by_topic(topic)
                if not pubs:
                    continue  # known only from subscribers: wait for a publisher
                best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in pubs)
                latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in pubs)
                if topic in self._subs:
                    if self._types[topic] not in types and topic not in self.writer.topic_counts():
                        self.get_logger().warning(f'{topic} carries {types}, not {self._types[topic]}: resubscribing')
                    elif self._reliable[topic] and best_effort:
                        # a best-effort publisher cannot serve a reliable subscription
                        self.get_logger().info(f'{topic}: a best-effort publisher appeared; resubscribing best effort')
                    elif self._latched[topic] and not latched:
                        # nor can a volatile publisher serve a transient-local one
                        self.get_logger().info(f'{topic}: a volatile publisher appeared; resubscribing volatile')
                    else:
                        continue
                    self.destroy_subscription(self._subs.pop(topic))
                if len(types) > 1:
                    self.get_logger().warning(f'{topic} carries several types {types}; recording {types[0]}')
                self._subscribe(topic, types[0], best_effort, transient_local=latched)

        def _subscribe(self, topic: str, type_name: str, best_effort: bool, why: str = '',
                       transient_local: bool = False) -> None:
            try:
                cls = message_class(type_name)
                message_definition(type_name)     # the schema must be buildable before the first message
            except BagError as exc:
                self.get_logger().error(f'not recording {topic}: {exc}')
                self._skipped.add(topic)
                return
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self._depth,
                             reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE)
            self._reliable[topic] = not best_effort
            self._latched[topic] = transient_local
            self._types[topic] = type_name
            self._subs[topic] = self.create_subscription(cls, topic, self._callback(topic, type_name), qos, raw=True)
            self.get_logger().info(f'recording {topic} [{type_name}] ({"best effort" if best_effort else "reliable"})'
                                   + (f' ({why})' if why else ''))

        def drain(self, limit: int) -> int:
            """Take every waiting message of every subscription directly (the executor's per-callback
            task machinery costs ~0.5 ms a message; this path keeps up with kHz topics). Returns the count."""
            taken = 0
            for sub in list(self._subs.values()):
                try:
                    with sub.handle:
                        while taken < limit:
                            item = sub.handle.take_message(sub.msg_type, True)
                            if item is None:
                                break
                            sub.callback(*item)
                            taken += 1
                except InvalidHandle:     # destroyed while resubscribing
                    continue
            return taken

        def _callback(self, topic: str, type_name: str):
            write = self.writer.write_serialized
            clock = self.get_clock()
            merge = self.merger is not None and topic == ACTUATOR_COMMAND.name
            offered: list = []

            def on_message(data: bytes, info) -> None:
                if not offered:   # the publishers' QoS, looked up once, for the channel metadata
                    offered.extend(i.qos_profile for i in self.get_publishers_info_by_topic(topic))
                source = info.get('source_timestamp') if isinstance(info, dict) else None
                now = clock.now().nanoseconds
                write(topic, type_name, data, now, offered_qos=offered or None, publish_time_ns=source)
                if merge:
                    self.merge_command(data, now)
            return on_message

        def merge_command(self, data: bytes, t_ns: int) -> None:
            """Feed one /flap/actuators/command message to the merger; write the ticks it closes."""
            from rclpy.serialization import deserialize_message
            from sensor_msgs.msg import JointState
            msg = deserialize_message(data, JointState)
            try:
                values = joint_state_to_dict(msg)
            except ValueError as exc:
                self.get_logger().warning(f'{ACTUATOR_COMMAND.name}: not merged: {exc}')
                return
            self.write_merged(self.merger.add(stamp_to_ns(msg.header.stamp), values), t_ns)

        def write_merged(self, ticks: list, t_ns: int) -> None:
            for stamp, names, positions in ticks:
                enc = cdr.joint_state(stamp, '', names, positions)
                self.writer.write_serialized(ACTUATOR_COMMAND_MERGED.name, enc.type_name, enc.data, t_ns)

    node = None
    code = 0
    try:
        node = Recorder()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while stop['signal'] is None and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)      # timers, and wakes up when a message waits
            while node.drain(DRAIN_BATCH) == DRAIN_BATCH and stop['signal'] is None:
                executor.spin_once(timeout_sec=0.0)  # let the timers run between big batches
            if node.batch_period_s > 0.0:
                time.sleep(node.batch_period_s)      # let the next batch gather (config/recorder.yaml)
        deadline = time.monotonic() + node.drain_s
        while time.monotonic() < deadline and rclpy.ok():
            executor.spin_once(timeout_sec=0.02)
            node.drain(DRAIN_BATCH)
    except (ConfigError, BagError) as exc:
        print(f'recorder_node: {exc}', file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            if node.merger is not None:
                node.write_merged(node.merger.flush(), node.get_clock().now().nanoseconds)
            node.writer.close()
            counts = node.writer.topic_counts()
            print(f'recorder_node: wrote {node.writer.message_count} messages on {len(counts)} topics to '
                  f'{node.writer.path}', file=sys.stderr, flush=True)
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


@quiet_on_stop
def main(args: list[str] | None = None) -> int:
    return run(sys.argv if args is None else args)


if __name__ == '__main__':
    sys.exit(main())
