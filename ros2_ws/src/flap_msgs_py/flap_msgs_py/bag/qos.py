"""Offered QoS profiles in rosbag2's format (metadata version 9)."""
from __future__ import annotations

from typing import Any

import yaml

from .types import _INFINITE_NS


def _duration_dict(ns: int) -> dict:
    ns = _INFINITE_NS if ns <= 0 or ns >= _INFINITE_NS else int(ns)
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def _policy_name(value: Any) -> str:
    name = getattr(value, 'name', None)
    return (name if name is not None else str(value)).lower()


def qos_dict(profile: Any) -> dict:
    """One offered QoS profile as rosbag2 (metadata version 9) writes it.

    profile: an rclpy QoSProfile, a contract QoS class name ('sensor', 'reliable', 'latched', 'clock') or a dict
    already in that form. Zero ("default") durations are written as rmw's infinite duration.
    """
    if isinstance(profile, dict):
        return profile
    if isinstance(profile, str):
        from ..contract import qos_profile
        profile = qos_profile(profile)

    def ns(d):
        return int(getattr(d, 'nanoseconds', d) or 0)

    return {
        'history': _policy_name(profile.history),
        'depth': int(profile.depth),
        'reliability': _policy_name(profile.reliability),
        'durability': _policy_name(profile.durability),
        'deadline': _duration_dict(ns(profile.deadline)),
        'lifespan': _duration_dict(ns(profile.lifespan)),
        'liveliness': _policy_name(profile.liveliness),
        'liveliness_lease_duration': _duration_dict(ns(profile.liveliness_lease_duration)),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def _qos_list(offered: Any) -> list[dict]:
    if offered is None:
        return []
    if isinstance(offered, (str, dict)) or hasattr(offered, 'reliability'):
        offered = [offered]
    return [qos_dict(p) for p in offered]


def default_qos_class(topic: str) -> str:
    """The contract's QoS class of a topic ('reliable' for topics outside the contract)."""
    from ..contract import TOPICS_BY_NAME
    t = TOPICS_BY_NAME.get(topic)
    return t.qos if t is not None else 'reliable'


def _parse_qos(text: str) -> list:
    if not text:
        return []
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return value if isinstance(value, list) else []
