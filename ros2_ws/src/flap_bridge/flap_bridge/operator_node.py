"""Operator commands of the bridge (rclpy clients of bridge_node):

    flap arm [--timeout S]       call /flap/bridge/arm (std_srvs/SetBool true); exit 0 armed, 1 refused
    flap disarm [--timeout S]    call it with false; exit 0 disarmed
    flap status [--timeout S]    print the next /flap/bridge/status as a table; exit 0 when one came

Exit 2 when the bridge does not answer within the timeout (no service / no status). The reply's
message is printed as the bridge gives it (e.g. 'arming refused: stale mocap pose ...').
"""
from __future__ import annotations

import argparse
import sys
import time

from flap_msgs_py.env import ensure_local_dds


def _parse(name: str, argv, doc: str):
    ap = argparse.ArgumentParser(prog=f'flap {name}', description=doc)
    ap.add_argument('--timeout', type=float, default=5.0, help='seconds to wait for the bridge (default 5)')
    return ap.parse_args(argv)


def _call_arm(data: bool, timeout_s: float) -> tuple[int, str]:
    import rclpy
    from std_srvs.srv import SetBool

    from flap_msgs_py.contract import BRIDGE_ARM
    rclpy.init()
    node = rclpy.create_node('flap_arm_cli')
    try:
        client = node.create_client(SetBool, BRIDGE_ARM.name)
        if not client.wait_for_service(timeout_sec=timeout_s):
            return 2, f'no bridge: service {BRIDGE_ARM.name} not available within {timeout_s} s'
        fut = client.call_async(SetBool.Request(data=data))
        rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout_s)
        if not fut.done():
            return 2, f'no answer from {BRIDGE_ARM.name} within {timeout_s} s'
        res = fut.result()
        return (0 if res.success else 1), res.message
    finally:
        node.destroy_node()
        rclpy.shutdown()


def arm_main(argv=None) -> int:
    a = _parse('arm', argv, 'arm the bridge (refused unless every input is fresh; see flap status)')
    ensure_local_dds()
    rc, msg = _call_arm(True, a.timeout)
    print(msg, file=sys.stdout if rc == 0 else sys.stderr)
    return rc


def disarm_main(argv=None) -> int:
    a = _parse('disarm', argv, 'disarm the bridge (failsafe pulses: motor stop, servos neutral)')
    ensure_local_dds()
    rc, msg = _call_arm(False, a.timeout)
    print(msg, file=sys.stdout if rc == 0 else sys.stderr)
    return rc


def read_status(timeout_s: float, node_name: str = 'flap_status_cli') -> tuple[dict[str, str] | None, int]:
    """(the next /flap/bridge/status as {key: value}, or None when none came within timeout_s; how many
    publishers the topic had by then)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from flap_msgs_py.contract import BRIDGE_STATUS, topic_qos
    rclpy.init()
    node = rclpy.create_node(node_name)
    got = []
    try:
        node.create_subscription(DiagnosticArray, BRIDGE_STATUS.name, got.append, topic_qos(BRIDGE_STATUS))
        deadline = time.monotonic() + timeout_s
        while not got and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        publishers = node.count_publishers(BRIDGE_STATUS.name)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    if not got:
        return None, publishers
    return {kv.key: kv.value for st in got[0].status for kv in st.values}, publishers


def status_main(argv=None) -> int:
    a = _parse('status', argv, 'print the bridge status (state, reason, rates, link)')
    ensure_local_dds()
    kv, _ = read_status(a.timeout)
    if kv is None:
        print(f'no bridge status within {a.timeout} s (is bridge_node running?)', file=sys.stderr)
        return 2
    width = max(len(k) for k in kv)
    for k, v in kv.items():
        print(f'{k:<{width}}  {v}')
    return 0
