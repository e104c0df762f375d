"""The interface contract and conversions (no ROS graph needed)."""
import math

import numpy as np
import pytest

from flap_msgs_py import contract, conversions as cv


def test_qos_classes():
    from rclpy.qos import ReliabilityPolicy
    assert contract.topic_qos(contract.POSE).reliability == ReliabilityPolicy.BEST_EFFORT
    assert contract.topic_qos(contract.IMU).reliability == ReliabilityPolicy.BEST_EFFORT
    assert contract.topic_qos(contract.ACTUATOR_COMMAND).reliability == ReliabilityPolicy.RELIABLE
    assert contract.topic_qos(contract.SETPOINT_ATTITUDE).reliability == ReliabilityPolicy.RELIABLE
    with pytest.raises(ValueError, match='unknown QoS class'):
        contract.qos_profile('fast')


def test_sim_only_check_names_the_subscriber_and_the_topics():
    contract.check_no_sim_only('eso_node', [contract.POSE.name, contract.IMU.name])
    with pytest.raises(RuntimeError, match=r"eso_node subscribes to sim-only topics \['/flap/ground_truth/odom'\]"):
        contract.check_no_sim_only('eso_node', [contract.POSE.name, contract.GROUND_TRUTH.name])


def test_topic_names_unique():
    names = [t.name for t in contract.ALL_TOPICS]
    assert len(names) == len(set(names))


@pytest.mark.parametrize('seed', range(5))
def test_quaternion_rotation_round_trip(seed):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    R = cv.quat_to_rot(q)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(cv.rot_to_quat(R), q, atol=1e-12)


def test_quaternion_rotates_as_expected():
    half = math.sqrt(0.5)
    R = cv.quat_to_rot([0, 0, half, half])  # +90 deg about z
    assert np.allclose(R @ [1, 0, 0], [0, 1, 0])


def test_euler_round_trip():
    R = cv.rot_from_euler_zyx(0.3, -0.4, 1.2)
    assert np.allclose(cv.euler_zyx_from_rot(R), [0.3, -0.4, 1.2])


def test_stamps():
    st = cv.seconds_to_stamp(12.345678901)
    assert (st.sec, st.nanosec) == (12, 345678901)
    assert cv.stamp_to_ns(st) == 12_345_678_901
    assert math.isclose(cv.stamp_to_seconds(st), 12.345678901)
    with pytest.raises(ValueError, match='negative'):
        cv.ns_to_stamp(-1)


def test_joint_state_build_and_merge():
    msg = cv.make_joint_state(5, {'rudder': 0.1, 'flap_frequency': 18.0})
    assert list(msg.name) == ['rudder', 'flap_frequency']
    d = cv.joint_state_to_dict(msg)
    merged, rejected = cv.merge_joint_values({'rudder': 0.0, 'wing_bias_left': 0.2},
                                             {**d, 'bogus': 1.0, 'wing_bias_left': float('nan')},
                                             allowed=contract.ACTUATOR_JOINTS)
    assert merged == {'rudder': 0.1, 'wing_bias_left': 0.2, 'flap_frequency': 18.0}
    assert set(rejected) == {'bogus', 'wing_bias_left'}
    assert 'unknown joint name' in rejected['bogus']
