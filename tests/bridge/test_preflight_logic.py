"""flap_bridge.preflight.evaluate without ROS: observations of a healthy graph are GO on every row,
and each fault turns its own row (and only the rows that depend on it) NO-GO."""
from __future__ import annotations

import copy
import math

import pytest

from flap_bridge.channel_map import ChannelMap
from flap_bridge.preflight import Observations, PoseSample, evaluate, table


def _healthy(cfg, n=200, rate_hz=100.0, t0=1000.0):
    pf = cfg['preflight']
    poses = [PoseSample(t0 + k / rate_hz, t0 + k / rate_hz - 0.005, (0.1, 0.2, 1.5), (0.0, 0.0, 0.0, 1.0))
             for k in range(n)]
    cmap = ChannelMap.from_dict(cfg['channels'])
    status = {'state': 'disarmed', 'reason': 'starts disarmed', 'ready': 'yes', 'protocol': 'multiprotocol',
              'port': '/dev/ttyUSB0', 'connected': 'True', 'tx_rate_hz': '50.0',
              'command_rate_hz': f'{pf["command_rate_min_hz"] * 2:.1f}', 'last_error': '',
              'pulses_us': ' '.join(f'{u:.0f}' for u in cmap.failsafe_us()),
              'geofence_min_m': ' '.join(f'{v:.9g}' for v in cfg['safety']['geofence_min_m']),
              'geofence_max_m': ' '.join(f'{v:.9g}' for v in cfg['safety']['geofence_max_m'])}
    return Observations(start_s=t0 - 0.005, end_s=t0 + (n - 1) / rate_hz + 0.005, mocap_topic='/mocap/pose',
                        poses=poses, bridge_status=status, control_publishers=set(pf['control_nodes']))


def _nogo(rows):
    return {r.name for r in rows if not r.go}


def test_healthy_graph_is_go(bridge_cfg):
    rows = evaluate(_healthy(bridge_cfg), bridge_cfg)
    assert _nogo(rows) == set(), table(rows)
    assert table(rows).splitlines()[-1] == 'GO'
    names = [r.name for r in rows]
    assert len(names) == len(set(names))
    assert {f'control {n}' for n in bridge_cfg['preflight']['control_nodes']} <= set(names)


def _pose(p, **kw):
    d = dict(rx_s=p.rx_s, stamp_s=p.stamp_s, position_m=p.position_m, quat_xyzw=p.quat_xyzw)
    d.update(kw)
    return PoseSample(**d)


def test_mocap_faults_each_turn_their_row(bridge_cfg):
    cfg = bridge_cfg
    obs = _healthy(cfg)
    obs.poses = obs.poses[::3]                                   # ~33 Hz
    assert _nogo(evaluate(obs, cfg)) == {'mocap rate'}
    obs = _healthy(cfg)
    del obs.poses[50:62]                                         # a 0.13 s hole
    assert _nogo(evaluate(obs, cfg)) == {'mocap max gap'}
    obs = _healthy(cfg)
    obs.end_s += cfg['safety']['pose_timeout_s'] * 2             # the stream stopped before the window ended
    assert 'mocap max gap' in _nogo(evaluate(obs, cfg))
    obs = _healthy(cfg)
    obs.poses[10] = _pose(obs.poses[10], position_m=(math.nan, 0.0, 1.0))
    assert _nogo(evaluate(obs, cfg)) == {'pose finite', 'pose in geofence'}
    obs = _healthy(cfg)
    obs.poses[10] = _pose(obs.poses[10], quat_xyzw=(0.0, 0.0, 0.0, 1.1))
    assert _nogo(evaluate(obs, cfg)) == {'quaternion'}
    obs = _healthy(cfg)
    obs.poses = [_pose(p, stamp_s=obs.poses[0].stamp_s) for p in obs.poses]   # frozen stamp
    assert 'pose stamps' in _nogo(evaluate(obs, cfg))
    obs = _healthy(cfg)
    obs.poses[-1] = _pose(obs.poses[-1], stamp_s=obs.poses[-1].rx_s - 2 * cfg['preflight']['pose_max_age_s'])
    assert 'pose age' in _nogo(evaluate(obs, cfg))
    obs = _healthy(cfg)
    x_out = cfg['safety']['geofence_max_m'][0] + 0.5
    obs.poses[-1] = _pose(obs.poses[-1], position_m=(x_out, 0.0, 1.0))
    assert _nogo(evaluate(obs, cfg)) == {'pose in geofence'}
    obs = _healthy(cfg)
    obs.poses = []
    nogo = _nogo(evaluate(obs, cfg))
    assert {'mocap rate', 'pose finite', 'pose in geofence'} <= nogo and 'serial link' not in nogo


def test_bridge_faults_each_turn_their_row(bridge_cfg):
    cfg = bridge_cfg
    cmap = ChannelMap.from_dict(cfg['channels'])
    m = cmap.specs['flap_frequency']

    def with_status(**kv):
        obs = _healthy(cfg)
        obs.bridge_status.update(kv)
        return _nogo(evaluate(obs, cfg))

    assert with_status(connected='False', last_error='port unplugged') == {'serial link'}
    assert with_status(tx_rate_hz='12.0') == {'TX rate'}
    assert with_status(ready="stale command 'rudder'") == {'ready to arm'}
    assert with_status(command_rate_hz='0.0') == {'command rate'}
    assert with_status(state='armed') == {'bridge state', 'failsafe pulses', 'motor stop'}
    assert with_status(state='failsafe') == {'bridge state', 'failsafe pulses', 'motor stop'}
    throttle = list(cmap.failsafe_us())
    throttle[m.channel] = m.value_to_us(m.value_max)             # a disarmed motor pulse that is a throttle
    assert with_status(pulses_us=' '.join(f'{u:.0f}' for u in throttle)) == {'failsafe pulses', 'motor stop'}
    servo = list(cmap.failsafe_us())
    servo[cmap.specs['rudder'].channel] += 100.0                 # another channel map
    assert with_status(pulses_us=' '.join(f'{u:.0f}' for u in servo)) == {'failsafe pulses'}
    assert with_status(geofence_max_m='3 3 -1') == {'geofence'}  # not a box
    assert with_status(geofence_max_m='30 30 30') == {'geofence'}  # not this config's box
    obs = _healthy(cfg)
    obs.bridge_status = None
    nogo = _nogo(evaluate(obs, cfg))
    assert {'bridge status', 'serial link', 'motor stop', 'geofence'} <= nogo and 'mocap rate' not in nogo


def test_control_faults_each_turn_their_row(bridge_cfg):
    cfg = bridge_cfg
    first, second = cfg['preflight']['control_nodes'][:2]
    obs = _healthy(cfg)
    obs.control_publishers.discard(first)
    assert _nogo(evaluate(obs, cfg)) == {f'control {first}'}
    obs = _healthy(cfg)
    obs.control_status = {second: (1, 'stale pose: outputs held'), first: (0, 'ok')}
    rows = evaluate(obs, cfg)
    assert _nogo(rows) == {f'control {second}'}
    assert 'WARN: stale pose' in next(r.value for r in rows if r.name == f'control {second}')


@pytest.mark.parametrize('nodes', [[], ['attitude_node']])
def test_control_rows_follow_the_config(bridge_cfg, nodes):
    cfg = copy.deepcopy(bridge_cfg)
    cfg['preflight']['control_nodes'] = nodes
    rows = evaluate(_healthy(cfg), cfg)
    assert [r.name for r in rows if r.name.startswith('control ')] == [f'control {n}' for n in nodes]
