"""`flap bench bag`: how fast the bag writer and reader are, against baselines measured in the same run.

    flap bench bag [--messages N]

Prints messages per second for
- BagWriter.write (rclpy message -> CDR -> zstd chunk), per message type;
- the floor under it: rclpy serialization alone, and the raw mcap Writer with pre-serialized bytes;
- open_bag().messages() (CDR -> rclpy message), against mcap-ros2-support's decoder on the same file.
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from flap_tools.bench.report import Stopwatch


def _samples():
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Imu, JointState
    js = JointState(name=['wing_bias_left', 'wing_bias_right', 'rudder', 'flap_frequency'],
                    position=[0.1, -0.1, 0.05, 18.0])
    return {'/flap/imu': Imu(), '/flap/pose': PoseStamped(), '/flap/actuators/command': js}


def _rate(n: int, seconds: float) -> str:
    return f'{n / seconds:12,.0f} msg/s  ({seconds / n * 1e6:6.1f} us/msg)'


def bag_main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='flap bench bag', description=__doc__.splitlines()[0])
    parser.add_argument('--messages', type=int, default=20000, help='messages per measurement')
    ns = parser.parse_args(argv or [])
    n = ns.messages
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message

    from flap_msgs_py.bag import BagWriter, message_definition, open_bag, type_name_of

    print(f'flap bench bag: {n} messages per row')
    with tempfile.TemporaryDirectory() as tmp:
        for topic, msg in _samples().items():
            with Stopwatch() as t_ser:
                for _ in range(n):
                    serialize_message(msg)

            data = serialize_message(msg)
            with open(Path(tmp) / f'raw{len(topic)}.mcap', 'wb') as f:
                raw = Writer(f, compression=CompressionType.ZSTD)
                raw.start(profile='ros2')
                sid = raw.register_schema(type_name_of(msg), 'ros2msg', message_definition(type_name_of(msg)).encode())
                cid = raw.register_channel(topic, 'cdr', sid)
                with Stopwatch() as t_raw:
                    for i in range(n):
                        raw.add_message(cid, log_time=i, data=data, publish_time=i)
                raw.finish()

            folder = Path(tmp) / topic.strip('/').replace('/', '_')
            with Stopwatch() as t_bag, BagWriter(folder) as w:
                for i in range(n):
                    w.write(topic, msg, i * 1000)
            print(f'{type_name_of(msg):32s} BagWriter.write        {_rate(n, t_bag.s)}')
            print(f'{"":32s}   baseline: serialize   {_rate(n, t_ser.s)}')
            print(f'{"":32s}   baseline: raw mcap    {_rate(n, t_raw.s)}')

            with Stopwatch() as t_read:
                got = sum(1 for _ in open_bag(folder).messages())
            with Stopwatch() as t_read2, open(w.path, 'rb') as f:
                got2 = sum(1 for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
            assert got == got2 == n, (got, got2, n)
            print(f'{"":32s} open_bag().messages    {_rate(n, t_read.s)}')
            print(f'{"":32s}   baseline: mcap_ros2   {_rate(n, t_read2.s)}')
    return 0
