"""CommandMerger: per-node actuator commands -> one message per tick, joints in the contract's order."""
import math

from flap_msgs_py import contract
from flap_msgs_py.command_merge import CommandMerger


def test_two_nodes_out_of_order_give_one_message_per_tick_in_fixed_order():
    m = CommandMerger()
    servos = lambda v: {'wing_bias_left': v, 'wing_bias_right': -v, 'rudder': 2 * v}  # noqa: E731
    out = []
    # as recorded over DDS: the trajectory node's flap_frequency for ticks 10, 20 before the servos of 10
    out += m.add(0, {'flap_frequency': 14.0})
    out += m.add(0, servos(0.0))
    out += m.add(10, {'flap_frequency': 14.1})
    out += m.add(20, {'flap_frequency': 14.2})
    out += m.add(10, servos(0.1))
    out += m.add(20, servos(0.2))
    assert [s for s, _, _ in out] == [0, 10, 20]
    assert all(names == contract.ACTUATOR_JOINTS for _, names, _ in out)
    assert out[2][2] == (0.2, -0.2, 0.4, 14.2)
    assert m.flush() == []


def test_a_missing_node_is_held_and_does_not_hold_the_topic_back():
    m = CommandMerger(max_open=2)
    first = m.add(0, {'wing_bias_left': 0.1, 'wing_bias_right': 0.1, 'rudder': 0.0, 'flap_frequency': 14.0})
    assert len(first) == 1
    assert m.add(10, {'rudder': 0.3}) == [] and m.add(20, {'rudder': 0.4}) == []
    closed = m.add(30, {'rudder': 0.5, 'flap_frequency': float('nan')})     # three open: the oldest closes
    assert [(s, p) for s, _, p in closed] == [(10, (0.1, 0.1, 0.3, 14.0))]
    rest = m.flush()
    assert [s for s, _, _ in rest] == [20, 30]
    assert rest[-1][2] == (0.1, 0.1, 0.5, 14.0)       # NaN rejected: the last good value kept


def test_joints_never_sent_are_nan_and_other_names_follow_the_contract_order():
    m = CommandMerger()
    m.add(0, {'flap_frequency_left': 30.0, 'rudder': 0.1})
    (stamp, names, pos), = m.flush()
    assert names == contract.ACTUATOR_JOINTS + ('flap_frequency_left',)
    assert math.isnan(pos[0]) and pos[2] == 0.1 and pos[4] == 30.0
