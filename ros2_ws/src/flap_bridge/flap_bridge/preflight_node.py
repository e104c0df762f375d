"""The rclpy side of `flap preflight`: listen to the topics for one window and return Observations.

The pose topic (sensor-data QoS, like the bridge's own subscription), /flap/bridge/status and
/flap/control/status are subscribed to. The pose window (`preflight.window_s`, wall clock:
time.time, the clock mocap stamps use) starts with the first pose, or after `preflight.discovery_s`
(DDS discovery) when none came; the statuses are kept from the start (the newest bridge status,
each control node's newest health). Then the graph is asked which nodes publish
/flap/control/status.
"""
from __future__ import annotations

import time
from typing import Mapping

from .preflight import Observations, PoseSample


def mocap_topic_of(cfg: Mapping) -> str:
    """The pose topic preflight measures: mocap.topic, or the bridge's /flap/pose for Qualisys."""
    from flap_msgs_py.contract import POSE
    return cfg['mocap']['topic'] if cfg['mocap']['source'] == 'ros' else POSE.name


def collect(cfg: Mapping, mocap_topic: str) -> Observations:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped

    from flap_msgs_py.contract import BRIDGE_STATUS, CONTROL_STATUS, qos_profile, topic_qos
    from flap_msgs_py.conversions import stamp_to_ns

    pf = cfg['preflight']
    rclpy.init()
    node = rclpy.create_node('flap_preflight')
    obs = Observations(start_s=0.0, end_s=0.0, mocap_topic=mocap_topic)
    measuring = [False]

    def on_pose(msg: PoseStamped) -> None:
        if not measuring[0]:
            measuring[0] = True                              # the window starts with the first pose
            obs.start_s = time.time()
        p, q = msg.pose.position, msg.pose.orientation
        obs.poses.append(PoseSample(time.time(), stamp_to_ns(msg.header.stamp) * 1e-9, (p.x, p.y, p.z),
                                    (q.x, q.y, q.z, q.w)))

    def on_bridge(msg: DiagnosticArray) -> None:
        obs.bridge_status = {kv.key: kv.value for st in msg.status for kv in st.values}

    def on_control(msg: DiagnosticArray) -> None:
        for st in msg.status:
            name = st.name.split('/', 1)[-1]                 # 'flap_control/<node>'
            obs.control_status[name] = (st.level[0] if isinstance(st.level, bytes) else int(st.level), st.message)

    try:
        node.create_subscription(PoseStamped, mocap_topic, on_pose, qos_profile('sensor'))
        node.create_subscription(DiagnosticArray, BRIDGE_STATUS.name, on_bridge, topic_qos(BRIDGE_STATUS))
        node.create_subscription(DiagnosticArray, CONTROL_STATUS.name, on_control, topic_qos(CONTROL_STATUS))
        _spin(rclpy, node, pf['discovery_s'], until=lambda: measuring[0])
        if not measuring[0]:
            measuring[0] = True
            obs.start_s = time.time()
        _spin(rclpy, node, pf['window_s'] - (time.time() - obs.start_s))
        obs.end_s = time.time()
        obs.control_publishers = {i.node_name for i in node.get_publishers_info_by_topic(CONTROL_STATUS.name)}
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return obs


def _spin(rclpy, node, duration_s: float, until=lambda: False) -> None:
    end = time.monotonic() + duration_s
    while time.monotonic() < end and not until():
        rclpy.spin_once(node, timeout_sec=min(0.01, max(0.0, end - time.monotonic())))
