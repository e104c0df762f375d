"""The Foxglove layout file: valid JSON, every panel placed, every topic from the contract; and, on
a DDS bag and an embedded bag, every plotted message path exists, resolves to numbers and each
series and each plot has one unit."""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import euler_zyx_from_rot, quat_to_rot

_UNIT = re.compile(r'\(([^()]+)\)$')
_STEP = re.compile(r'([A-Za-z_][A-Za-z0-9_]*|@[a-z]+)(?:\[(-?\d+)\])?')


def _leaves(node):
    if isinstance(node, str):
        return [node]
    return _leaves(node['first']) + _leaves(node['second'])


def _layout(repo_root):
    return json.loads((repo_root / 'config' / 'foxglove' / 'flap_layout.json').read_text())


def _plotted(layout):
    """[(panel, path value, label)] of every Plot panel."""
    return [(pid, p['value'], p['label']) for pid, cfg in layout['configById'].items() if pid.startswith('Plot!')
            for p in cfg['paths']]


def _split(value: str, topics) -> tuple[str, list]:
    topic = max((t for t in topics if value == t or value.startswith(t + '.')), key=len, default=None)
    assert topic is not None, f'{value}: no topic of the bag'
    rest = value[len(topic) + 1:]
    steps = [_STEP.fullmatch(s) for s in rest.split('.')] if rest else []
    assert all(steps), f'{value}: a step outside the message path subset this test reads'
    return topic, [(m.group(1), None if m.group(2) is None else int(m.group(2))) for m in steps]


def _resolve(msg, steps):
    """Foxglove message path steps (fields, [i], @rpy, @degrees, @norm) on one message."""
    v = msg
    for name, index in steps:
        if name == '@rpy':
            roll, pitch, yaw = euler_zyx_from_rot(quat_to_rot([v.x, v.y, v.z, v.w]))
            v = {'roll': roll, 'pitch': pitch, 'yaw': yaw}
        elif name == '@degrees':
            v = math.degrees(v)
        elif name == '@norm':
            v = math.sqrt(v.x ** 2 + v.y ** 2 + v.z ** 2)
        else:
            v = v[name] if isinstance(v, dict) else getattr(v, name)
        if index is not None:
            v = v[index]
    return v


def test_layout_shows_pose_attitude_robot_and_aero_markers(repo_root):
    layout = _layout(repo_root)
    panels = layout['configById']
    assert sorted(_leaves(layout['layout'])) == sorted(panels)
    three_d = panels['3D!flap']
    assert three_d['topics']['/flap/pose']['visible'] and three_d['topics']['/flap/aero/markers']['visible']
    assert three_d['topics'][C.TF.name]['visible']
    assert any(la.get('topic') == C.ROBOT_DESCRIPTION.name for la in three_d['layers'].values())
    att = [p['value'] for p in panels['Plot!attitude']['paths']]
    assert any('/flap/pose.pose.orientation.@rpy.roll' in v for v in att)
    assert any(v.startswith('/flap/setpoint/attitude.') for v in att)
    known = set(C.TOPICS_BY_NAME) | {t.name for t in C.BAG_ONLY_TOPICS}
    paths = [v for _, v, _ in _plotted(layout)] + list(three_d['topics']) + [panels['RawMessages!cmd']['topicPath']]
    for v in paths:
        topic = re.match(r'(/[A-Za-z0-9_/]+?)(\.|$)', v).group(1)
        assert topic in known, f'{v}: topic {topic} is not in flap_msgs_py.contract'
    for panel, v, label in _plotted(layout):
        assert _UNIT.search(label), f'{panel}: {v}: label {label!r} names no unit'
        assert len({_UNIT.search(lab).group(1) for p, _, lab in _plotted(layout) if p == panel}) == 1, \
            f'{panel} mixes units'


@pytest.fixture(scope='module')
def embedded_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp('layout') / 'embedded'
    proc = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'run', 'hover', '--duration', '2', '--out', str(out),
                           '--no-progress'], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


@pytest.fixture(scope='module')
def dds_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp('layout') / 'dds'
    proc = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'launch', 'closed_loop', 'scenario:=hover',
                           'task:=hover', 'pacing:=lockstep', 'duration_s:=2', 'layout:=per_node', '--record', str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out


def _check_bag(repo_root, path):
    from flap_msgs_py.bag import open_bag
    layout = _layout(repo_root)
    bag = open_bag(path)
    topics = bag.topics()
    for panel, value, label in _plotted(layout):
        topic, steps = _split(value, topics)
        msgs = [m for _, _, m in bag.messages([topic])]
        assert len(msgs) > 10, f'{value}: {len(msgs)} messages'
        values = np.array([_resolve(m, steps) for m in msgs], dtype=float)
        assert np.all(np.isfinite(values)), f'{value}: non-finite values'
        unit = _UNIT.search(label).group(1)
        if topic == C.ACTUATOR_COMMAND_MERGED.name:
            # a series is one joint: the same name at that index in every message, in the label's unit
            (field, index), = steps
            names = {tuple(m.name)[index] for m in msgs}
            assert field == 'position' and names == {C.ACTUATOR_JOINTS[index]}, f'{value}: joints {names}'
            assert label.startswith(C.ACTUATOR_JOINTS[index]) and unit == C.ACTUATOR_UNITS[C.ACTUATOR_JOINTS[index]]
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
              for _, _, m in bag.messages([C.ACTUATOR_COMMAND_MERGED.name])]
    assert stamps == sorted(set(stamps)), 'one merged command per control tick'
    ticks = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, _, m in bag.messages([C.ACTUATOR_COMMAND.name])}
    assert set(stamps) == ticks
    return topics


def test_layout_paths_resolve_in_an_embedded_bag(repo_root, embedded_bag):
    topics = _check_bag(repo_root, embedded_bag)
    assert C.TF.name in topics and C.ROBOT_DESCRIPTION.name in topics


@pytest.mark.ros
@pytest.mark.slow  # the closed-loop graph with every control node a process (layout:=per_node)
def test_layout_paths_resolve_in_a_dds_bag(repo_root, dds_bag):
    from flap_msgs_py.bag import open_bag
    topics = _check_bag(repo_root, dds_bag)
    assert C.TF.name in topics and C.ROBOT_DESCRIPTION.name in topics
    # the per-node messages stay as sent: two publishers, each its own joints
    names = {tuple(m.name) for _, _, m in open_bag(dds_bag).messages([C.ACTUATOR_COMMAND.name])}
    assert (C.JOINT_FLAP_FREQUENCY,) in names and len(names) == 2
