"""flap_msgs_py.cdr.size: the exact CDR length equals what a real DDS subscriber receives.

rclpy's serialize_message returns an estimated-size buffer (with an uninitialised tail for e.g. a
JointState whose last float64 sequence is empty); the bag writer cuts it to cdr_size().
"""
from __future__ import annotations

import time

import pytest

from flap_msgs_py.cdr.size import cdr_size, exact_cdr


def _samples():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Point, Transform, Twist
    from sensor_msgs.msg import JointState, PointCloud2, PointField
    from std_msgs.msg import ColorRGBA, Empty, Float64MultiArray, String
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
    from visualization_msgs.msg import Marker, MarkerArray

    from flap_msgs_py.bag import message_class
    from flap_msgs_py.contract import ALL_TOPICS
    out = [message_class(t)() for t in sorted({t.type for t in ALL_TOPICS})]
    out += [
        JointState(name=['wing_bias_left'], position=[0.1]),
        JointState(name=['wing_bias_left', 'rudder'], position=[0.1, 0.2], velocity=[1.0, 2.0]),
        String(data='h\u00e9llo'), Empty(), Float64MultiArray(), Float64MultiArray(data=[1.0, 2.0, 3.0]),
        PointCloud2(fields=[PointField(name='x', offset=0, datatype=7, count=1)], data=bytes(range(13)),
                    height=1, width=1),
        MarkerArray(markers=[Marker(ns='n', points=[Point(x=1.0)], colors=[ColorRGBA(r=1.0)], text='abc'), Marker()]),
        DiagnosticArray(status=[DiagnosticStatus(name='s', message='m', values=[KeyValue(key='k', value='v')])]),
        MultiDOFJointTrajectory(joint_names=['base'], points=[
            MultiDOFJointTrajectoryPoint(transforms=[Transform()], velocities=[Twist()])]),
    ]
    return out


def test_trimmed_bytes_decode_to_the_same_message():
    from rclpy.serialization import deserialize_message, serialize_message
    for msg in _samples():
        data = serialize_message(msg)
        size = cdr_size(msg)
        assert size is not None and size <= len(data), type(msg).__name__
        assert deserialize_message(data[:size], type(msg)) == msg


def test_empty_last_double_sequence_is_where_rclpy_overshoots():
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    msg = JointState(name=['a'], position=[1.0])
    assert cdr_size(msg) == 52 < len(serialize_message(msg))


@pytest.mark.ros
def test_size_equals_the_bytes_a_dds_subscriber_receives():
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import serialize_message
    from rclpy.node import Node
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node('cdr_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        mismatches = []
        for i, msg in enumerate(_samples()):
            got: list[bytes] = []
            topic = f'/cdr_probe_{i}'
            node.create_subscription(type(msg), topic, lambda b, got=got: got.append(bytes(b)), 10, raw=True)
            pub = node.create_publisher(type(msg), topic, 10)
            deadline = time.monotonic() + 10
            while not got and time.monotonic() < deadline:
                pub.publish(msg)
                executor.spin_once(timeout_sec=0.05)
            assert got, f'{topic}: nothing received'
            wire, size = got[0], cdr_size(msg)
            # the DDS payload may end with up to 3 zero bytes of padding to a 4-byte boundary
            if not (len(wire) == size or (0 < len(wire) - size <= 3 and wire[size:] == bytes(len(wire) - size))):
                mismatches.append((type(msg).__name__, len(wire), size))
            elif exact_cdr(msg, serialize_message(msg)) != wire[:size]:      # byte for byte, padding included
                mismatches.append((type(msg).__name__, 'bytes differ'))
        assert not mismatches
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_identical_messages_give_identical_bytes():
    """rclpy leaves alignment padding uninitialised; exact_cdr zeroes it (deterministic bag files)."""
    from rclpy.serialization import serialize_message
    from geometry_msgs.msg import Vector3Stamped
    from flap_msgs_py.cdr.size import padding_gaps
    msg = Vector3Stamped()
    msg.header.frame_id = 'w'          # header 4 + stamp 8 + length 4 + 'w\0' 2 = 18, padding to 20 for x
    gaps = padding_gaps(msg)
    assert gaps == [(18, 20)]
    outs = set()
    for _ in range(50):
        junk = [bytearray(b'\xab' * n) for n in range(1, 200)]   # churn the heap between calls
        outs.add(exact_cdr(msg, serialize_message(msg)))
        del junk
    assert len(outs) == 1
    out = outs.pop()
    assert out[18:20] == b'\0\0' and len(out) == cdr_size(msg)
