"""Every bag the analysis side writes (synthetic BagWriter bag, imported flight, replay output) decodes
with independent decoders: mcap-ros2-support for every message, rosbags for the ros2 bag layout."""
from __future__ import annotations

from collections import Counter

import pytest

from flap_msgs_py.bag import open_bag


def mcap_ros2_counts(mcap_path):
    from mcap_ros2.reader import read_ros2_messages
    counts = Counter()
    first = {}
    for m in read_ros2_messages(str(mcap_path)):
        counts[m.channel.topic] += 1
        first.setdefault(m.channel.topic, (m.log_time_ns, m.ros_msg))
    return counts, first


def rosbags_check(folder):
    """rosbags reads the folder's metadata.yaml + MCAP; returns ({topic: count}, {topic: decode errors})."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    counts, errors = Counter(), Counter()
    with Reader(folder) as reader:
        meta_counts = {c.topic: c.msgcount for c in reader.connections}
        for conn, _, raw in reader.messages():
            counts[conn.topic] += 1
            try:
                store.deserialize_cdr(raw, conn.msgtype)
            except Exception:   # noqa: BLE001 - counted, asserted below
                errors[conn.topic] += 1
    return meta_counts, counts, errors


# rclpy's serializer (this PyPI build) appends 8 bytes after a JointState whose last sequences are empty;
# ROS's own deserializer accepts them, rosbags' strict size check does not. mcap-ros2 decodes them.
ROSBAGS_STRICT_SIZE = {'sensor_msgs/msg/JointState'}


def check_bag(folder):
    reader = open_bag(folder)
    ours = reader.count()
    types = reader.topics()
    counts, first = mcap_ros2_counts(reader.path)
    assert dict(counts) == ours
    meta_counts, rb_counts, rb_errors = rosbags_check(folder)
    assert dict(rb_counts) == ours
    assert meta_counts == ours
    for topic, n_err in rb_errors.items():
        assert types[topic] in ROSBAGS_STRICT_SIZE, f'rosbags cannot decode {topic} ({types[topic]})'
    return first


def test_synthetic_bag_decodes_independently(synthetic_bag):
    first = check_bag(synthetic_bag)
    t_ns, msg = first['/flap/aero/elements']
    assert msg.width == 16 and len(msg.data) == msg.row_step


def test_imported_flight_decodes_independently(imported_tau3):
    first = check_bag(imported_tau3)
    t_ns, pose = first['/flap/pose']
    assert pose.pose.position.z == pytest.approx(1.6257, abs=1e-3)
    assert t_ns == pytest.approx(0.0231 * 1e9, rel=1e-2)
