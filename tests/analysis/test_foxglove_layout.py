"""The Foxglove layout file: valid JSON, every panel placed, every topic from the contract."""
from __future__ import annotations

import json
import re

from flap_msgs_py import contract as C


def _leaves(node):
    if isinstance(node, str):
        return [node]
    return _leaves(node['first']) + _leaves(node['second'])


def test_layout_shows_pose_attitude_and_aero_markers(repo_root):
    layout = json.loads((repo_root / 'config' / 'foxglove' / 'flap_layout.json').read_text())
    panels = layout['configById']
    assert sorted(_leaves(layout['layout'])) == sorted(panels)
    three_d = panels['3D!flap']['topics']
    assert three_d['/flap/pose']['visible'] and three_d['/flap/aero/markers']['visible']
    att = [p['value'] for p in panels['Plot!attitude']['paths']]
    assert any('/flap/pose.pose.orientation.@rpy.roll' in v for v in att)
    assert any(v.startswith('/flap/setpoint/attitude.') for v in att)
    known = set(C.TOPICS_BY_NAME)
    paths = [p['value'] for cfg in panels.values() for p in cfg.get('paths', [])]
    paths += list(three_d) + [panels['RawMessages!cmd']['topicPath']]
    for v in paths:
        topic = re.match(r'(/[A-Za-z0-9_/]+?)(\.|$)', v).group(1)
        assert topic in known, f'{v}: topic {topic} is not in flap_msgs_py.contract'
