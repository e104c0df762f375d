"""`flap preflight`: go/no-go checks of the real-flight graph over DDS, before arming.

    flap preflight [--config bridge.yaml] [--mocap-topic /mocap/flapper/pose]

Listens (preflight_node, rclpy) for `preflight.window_s` to the mocap pose topic (`mocap.topic`;
the bridge's /flap/pose when mocap.source is qualisys), from its first pose or after
`preflight.discovery_s` of DDS discovery without one, and to /flap/bridge/status and
/flap/control/status, and asks the graph which nodes publish the control status. `evaluate` (no ROS) turns what was seen into one row per check:

  mocap rate, mocap max gap     the pose topic at >= preflight.mocap_rate_min_hz, no gap (window
                                ends included) over safety.pose_timeout_s
  pose finite, quaternion, pose stamps, pose age, pose in geofence
                                every pose finite with | |q| - 1 | <= quaternion_norm_tol, stamps
                                strictly advancing, the newest within pose_max_age_s of its
                                receipt, inside [geofence_min_m, geofence_max_m]
  bridge status, serial link, TX rate, bridge state, ready to arm, command rate
                                the bridge runs (status), its port is open, frames at >=
                                tx_rate_min_hz, state disarmed, arming would be accepted, commands
                                at >= command_rate_min_hz
  failsafe pulses, motor stop   the pulses the disarmed bridge sends are this config's failsafe
                                pulses, and the motor channel's one is the stop (<= 0 Hz)
  geofence                      a box (min < max on every axis), the same in the bridge and here
  control <node>                each of preflight.control_nodes publishes /flap/control/status and
                                reported no WARN / ERROR during the window (a node reports its
                                health when it changes: a warning older than the window shows up
                                through the command rate and the bridge's readiness instead)

Prints the table (check, value, limit, GO / NO-GO, fix). Exit 0 when every check is GO, 1 on any
NO-GO, 2 on bad usage or a config refused at load.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from typing import Mapping, Sequence

from flap_msgs_py.contract import JOINT_FLAP_FREQUENCY

from .channel_map import ChannelMap

LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


@dataclass(frozen=True)
class PoseSample:
    """One pose: receipt time and its own stamp (wall clock, s), position (world, m), quaternion x y z w."""

    rx_s: float
    stamp_s: float
    position_m: tuple[float, float, float]
    quat_xyzw: tuple[float, float, float, float]


@dataclass
class Observations:
    """What the collector saw during the window [start_s, end_s] (wall clock, s)."""

    start_s: float
    end_s: float
    mocap_topic: str
    poses: list[PoseSample] = field(default_factory=list)
    bridge_status: dict[str, str] | None = None              # the newest /flap/bridge/status
    control_publishers: set[str] = field(default_factory=set)  # nodes publishing /flap/control/status
    control_status: dict[str, tuple[int, str]] = field(default_factory=dict)  # node -> newest (level, message)


@dataclass(frozen=True)
class Check:
    name: str
    value: str
    limit: str
    go: bool
    fix: str = ''


def _vec(text: str) -> list[float] | None:
    try:
        return [float(v) for v in text.split()]
    except (AttributeError, ValueError):
        return None


def _mocap_checks(obs: Observations, cfg: Mapping) -> list[Check]:
    pf, safety = cfg['preflight'], cfg['safety']
    topic = obs.mocap_topic
    poses = obs.poses
    no_pose = f'no pose on {topic}: start the mocap driver / check mocap.topic (or --mocap-topic)'
    rate_min, gap_max = pf['mocap_rate_min_hz'], safety['pose_timeout_s']
    if len(poses) < 2:
        rows = [Check('mocap rate', f'{len(poses)} poses in {obs.end_s - obs.start_s:.1f} s', f'>= {rate_min:g} Hz',
                      False, no_pose)]
        rows.append(Check('mocap max gap', 'n/a', f'<= {gap_max:g} s', False, no_pose))
        rows += [Check(n, 'n/a', lim, False, no_pose) for n, lim in (
            ('pose finite', 'all finite'), ('quaternion', f'| |q| - 1 | <= {pf["quaternion_norm_tol"]:g}'),
            ('pose stamps', 'strictly advancing'), ('pose age', f'<= {pf["pose_max_age_s"]:g} s'),
            ('pose in geofence', 'inside the box'))]
        return rows
    rx = [p.rx_s for p in poses]
    rate = (len(rx) - 1) / (rx[-1] - rx[0]) if rx[-1] > rx[0] else math.inf
    gaps = [b - a for a, b in zip([obs.start_s] + rx, rx + [obs.end_s])]
    gap = max(gaps)
    rows = [Check('mocap rate', f'{rate:.1f} Hz on {topic}', f'>= {rate_min:g} Hz', rate >= rate_min,
                  'check the mocap system rate and network (preflight.mocap_rate_min_hz)'),
            Check('mocap max gap', f'{gap:.3f} s', f'<= {gap_max:g} s (safety.pose_timeout_s)', gap <= gap_max,
                  'the stream stalls: body occluded, network or mocap PC overloaded')]
    bad = [p for p in poses if not all(math.isfinite(v) for v in (*p.position_m, *p.quat_xyzw))]
    rows.append(Check('pose finite', f'{len(bad)} of {len(poses)} not finite', 'all finite', not bad,
                      'the body is not tracked: check markers and the body definition'))
    tol = pf['quaternion_norm_tol']
    errs = [abs(math.sqrt(sum(q * q for q in p.quat_xyzw)) - 1.0) for p in poses if p not in bad]
    worst = max(errs) if errs else math.nan
    rows.append(Check('quaternion', f'| |q| - 1 | = {worst:.2g}', f'<= {tol:g}', bool(errs) and worst <= tol,
                      'the driver sends a non-unit quaternion: check its output (or the topic type)'))
    stamps = [p.stamp_s for p in poses]
    stuck = sum(1 for a, b in zip(stamps, stamps[1:]) if not b > a)
    rows.append(Check('pose stamps', f'{stuck} of {len(stamps) - 1} not advancing', 'strictly advancing',
                      stuck == 0, 'the driver repeats or reorders stamps (a frozen stream counts as stale)'))
    age = poses[-1].rx_s - poses[-1].stamp_s
    lim = pf['pose_max_age_s']
    rows.append(Check('pose age', f'{age:+.3f} s (receipt - stamp)', f'|age| <= {lim:g} s', abs(age) <= lim,
                      'stamps are old or the clocks differ: sync the mocap PC and this machine (chrony/PTP)'))
    lo, hi = safety['geofence_min_m'], safety['geofence_max_m']
    outside = [p for p in poses if p not in bad and not all(a <= v <= b for v, a, b in zip(p.position_m, lo, hi))]
    last = poses[-1].position_m
    rows.append(Check('pose in geofence', f'{" ".join(f"{v:.2f}" for v in last)} m; {len(outside)} outside',
                      f'{lo} .. {hi} m', not bad and not outside,
                      'put the robot inside the box, or set safety.geofence_*_m to the flight volume'))
    return rows


def _bridge_checks(obs: Observations, cfg: Mapping) -> list[Check]:
    pf = cfg['preflight']
    st = obs.bridge_status
    names = ('serial link', 'TX rate', 'bridge state', 'ready to arm', 'command rate', 'failsafe pulses',
             'motor stop', 'geofence')
    if st is None:
        fix = 'start bridge_node (flap launch flight ...) on this DDS domain'
        return [Check('bridge status', 'none in the window', 'one /flap/bridge/status', False, fix)] + \
               [Check(n, 'n/a', '', False, 'needs the bridge status') for n in names]
    rows = [Check('bridge status', f'{st.get("protocol", "?")} on {st.get("port", "?")}', 'one /flap/bridge/status',
                  True)]
    up = st.get('connected') == 'True'
    rows.append(Check('serial link', 'open' if up else f'closed: {st.get("last_error", "")}', 'port open', up,
                      'plug in the TX module / check serial.port and the dialout group'))
    tx = float(st.get('tx_rate_hz', 'nan'))
    rows.append(Check('TX rate', f'{tx:.1f} Hz', f'>= {pf["tx_rate_min_hz"]:g} Hz', tx >= pf['tx_rate_min_hz'],
                      'the bridge is starved of CPU: serial.realtime_priority, fewer processes'))
    state = st.get('state', '?')
    rows.append(Check('bridge state', f'{state}: {st.get("reason", "")}', 'disarmed', state == 'disarmed',
                      'flap disarm (preflight runs before arming; a failsafe: read its reason first)'))
    ready = st.get('ready', '?')
    rows.append(Check('ready to arm', ready, 'yes', ready == 'yes', 'the input named is stale or out of range'))
    cr = float(st.get('command_rate_hz', 'nan'))
    rows.append(Check('command rate', f'{cr:.1f} Hz', f'>= {pf["command_rate_min_hz"]:g} Hz',
                      cr >= pf['command_rate_min_hz'], 'the control nodes do not publish: see the control rows'))
    cmap = ChannelMap.from_dict(cfg['channels'])
    want = cmap.failsafe_us()
    got = _vec(st.get('pulses_us', '')) or []
    same = len(got) == len(want) and all(abs(g - w) <= 0.5 for g, w in zip(got, want))
    if state != 'disarmed':
        rows.append(Check('failsafe pulses', 'not disarmed: pulses are commands', 'config failsafe_us', False,
                          'flap disarm, then run preflight again'))
    else:
        rows.append(Check('failsafe pulses', ' '.join(f'{u:.0f}' for u in got[:len(cmap.specs)]) or 'none',
                          ' '.join(f'{u:.0f}' for u in want[:len(cmap.specs)]) + ' (config)', same,
                          'the bridge runs another channel map: restart it with this config (-p config:=...)'))
    m = cmap.specs[JOINT_FLAP_FREQUENCY]
    motor_us = got[m.channel] if m.channel < len(got) else math.nan
    f_hz = m.us_to_value(motor_us)
    rows.append(Check('motor stop', f'ch {m.channel}: {motor_us:.0f} us = {f_hz:.2f} Hz', '<= 0 Hz when disarmed',
                      state == 'disarmed' and f_hz <= 0.0,
                      'the disarmed motor pulse is a throttle: fix channels.joints.flap_frequency.failsafe_us'))
    lo, hi = _vec(st.get('geofence_min_m', '')), _vec(st.get('geofence_max_m', ''))
    mine = (list(cfg['safety']['geofence_min_m']), list(cfg['safety']['geofence_max_m']))
    box = lo is not None and hi is not None and len(lo) == len(hi) == 3 and all(a < b for a, b in zip(lo, hi))
    same_box = box and all(abs(a - b) <= 1e-6 for a, b in zip(lo + hi, mine[0] + mine[1]))
    rows.append(Check('geofence', f'{lo} .. {hi} m', 'min < max on x y z, = config', same_box,
                      'set safety.geofence_min_m / geofence_max_m to the flight volume; restart the bridge'))
    return rows


def _control_checks(obs: Observations, cfg: Mapping) -> list[Check]:
    rows = []
    for name in cfg['preflight']['control_nodes']:
        limit = 'publishes /flap/control/status, no WARN/ERROR'
        if name not in obs.control_publishers:
            rows.append(Check(f'control {name}', 'not running', limit, False, f'start {name} (flap launch flight)'))
            continue
        level, message = obs.control_status.get(name, (0, ''))
        value = 'running' if not message else f'{LEVELS.get(level, level)}: {message}'
        rows.append(Check(f'control {name}', value, limit, level == 0,
                          f'see the log of {name}; its inputs are NaN or stale'))
    return rows


def evaluate(obs: Observations, cfg: Mapping) -> list[Check]:
    """The go/no-go rows for what was observed, against the validated bridge config cfg."""
    return _mocap_checks(obs, cfg) + _bridge_checks(obs, cfg) + _control_checks(obs, cfg)


def table(rows: Sequence[Check]) -> str:
    """The rows as an aligned text table, and a last line GO / NO-GO."""
    head = ('check', 'value', 'limit', 'result', 'fix')
    cells = [head] + [(r.name, r.value, r.limit, 'GO' if r.go else 'NO-GO', '' if r.go else r.fix) for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(4)]
    lines = ['  '.join(c[i].ljust(widths[i]) for i in range(4)) + '  ' + c[4] for c in cells]
    lines.insert(1, '  '.join('-' * w for w in widths) + '  ---')
    nogo = sum(1 for r in rows if not r.go)
    lines.append('GO' if nogo == 0 else f'NO-GO: {nogo} of {len(rows)} checks')
    return '\n'.join(line.rstrip() for line in lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='flap preflight', description='go/no-go checks before arming the real robot')
    ap.add_argument('--config', default='bridge.yaml', help='bridge config (default config/bridge.yaml)')
    ap.add_argument('--mocap-topic', default='', help="mocap pose topic (default: the config's mocap.topic)")
    try:
        a = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    from flap_msgs_py.config import ConfigError
    from flap_msgs_py.env import ensure_local_dds

    from .config import load_bridge_config
    try:
        cfg = load_bridge_config(a.config)
        ChannelMap.from_dict(cfg['channels'])
    except ConfigError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    ensure_local_dds()
    from .preflight_node import collect, mocap_topic_of
    obs = collect(cfg, a.mocap_topic or mocap_topic_of(cfg))
    rows = evaluate(obs, cfg)
    print(table(rows))
    return 0 if all(r.go for r in rows) else 1


if __name__ == '__main__':
    sys.exit(main())
