"""Schema of config/bridge.yaml (checked with flap_msgs_py.config) and its loader.

    cfg = load_bridge_config()            # config/bridge.yaml, section 'bridge'
    cfg['serial']['tx_rate_hz']
"""
from __future__ import annotations

import copy
import os

from flap_msgs_py.config import ConfigError, Field, config_path, load_config, read_yaml, validate
from flap_msgs_py.contract import JOINT_FLAP_FREQUENCY

BRIDGE_CONFIG = 'bridge.yaml'

CHANNEL = {
    'channel': Field(int, range=(0, 15), doc='RC channel, 0-based'),
    'neutral_us': Field(float, unit='us', range=(500, 2500), doc='pulse width at joint value 0'),
    'us_per_unit': Field(float, range=(1e-6, None), doc='us per joint unit (us/rad or us/Hz)'),
    'inverted': Field(bool, default=False, doc='true: larger values give shorter pulses'),
    'min_us': Field(float, unit='us', range=(500, 2500)),
    'max_us': Field(float, unit='us', range=(500, 2500)),
    'value_min': Field(float, doc='lower joint limit, joint units (rad or Hz)'),
    'value_max': Field(float, doc='upper joint limit, joint units (rad or Hz)'),
    'failsafe_us': Field(float, unit='us', range=(500, 2500), default=None,
                         doc='pulse sent when not armed; default neutral_us'),
}

SCHEMA = {
    'serial': {
        'port': Field(str, doc='serial device path'),
        'protocol': Field(str, choices=('multiprotocol', 'sbus', 'crsf')),
        'tx_rate_hz': Field(float, unit='Hz', range=(1.0, 500.0)),
        'max_gap_s': Field(float, unit='s', range=(0.001, 1.0)),
        'reconnect_period_s': Field(float, unit='s', range=(0.01, 60.0)),
        'realtime_priority': Field(int, range=(0, 99), default=0,
                                   doc='SCHED_FIFO priority of the whole bridge_node process (0 = off)'),
        'multiprotocol': {
            'protocol': Field(int, range=(0, 255)),
            'sub_protocol': Field(int, range=(0, 7)),
            'rx_num': Field(int, range=(0, 63)),
            'option': Field(int, range=(-128, 127)),
            'low_power': Field(bool, default=False),
            'frame_len': Field(int, choices=(26, 27), default=27),
        },
        'crsf_address': Field(int, range=(0, 255), default=0xC8),
    },
    'channels': {
        'count': Field(int, range=(1, 16), default=16),
        'unused_us': Field(float, unit='us', range=(500, 2500)),
        'band_from_robot': Field(str, default='', doc="robot name/path whose flight.frequency_band limits "
                                 "flap_frequency (replacing its value_min/value_max); '' = use those"),
        'joints': Field(dict, item=CHANNEL, doc='joint name -> channel spec'),
    },
    'safety': {
        'command_timeout_s': Field(float, unit='s', range=(0.001, 10.0)),
        'pose_timeout_s': Field(float, unit='s', range=(0.001, 10.0)),
        'geofence_min_m': Field(list, item=Field(float, unit='m'), length=3),
        'geofence_max_m': Field(list, item=Field(float, unit='m'), length=3),
        'command_abs_max': Field(float, range=(1e-6, None),
                                 doc='joint values of larger magnitude are treated like NaN (joint units)'),
    },
    'mocap': {
        'source': Field(str, choices=('ros', 'qualisys')),
        'topic': Field(str),
        'dropout_s': Field(float, unit='s', range=(0.001, 10.0)),
        'rate_filter_w_n': Field(float, unit='rad/s', range=(1e-3, None)),
        'rate_filter_zeta': Field(float, range=(1e-3, 10.0)),
        'qualisys': {
            'host': Field(str),
            'port': Field(int, range=(1, 65535)),
            'body': Field(str),
            'version': Field(str),
            'frames': Field(str),
            'reconnect_period_s': Field(float, unit='s', range=(0.01, 60.0)),
        },
    },
    'status_rate_hz': Field(float, unit='Hz', range=(0.1, 100.0)),
    'preflight': {
        'discovery_s': Field(float, unit='s', range=(0.0, 30.0), doc='DDS discovery wait before measuring'),
        'window_s': Field(float, unit='s', range=(0.1, 60.0), doc='how long the topics are measured'),
        'mocap_rate_min_hz': Field(float, unit='Hz', range=(0.1, None)),
        'pose_max_age_s': Field(float, unit='s', range=(0.0, 10.0),
                                doc='|receipt time - own stamp| of the newest pose, at most'),
        'quaternion_norm_tol': Field(float, range=(0.0, 1.0), doc='| |q| - 1 | at most'),
        'tx_rate_min_hz': Field(float, unit='Hz', range=(0.1, None)),
        'command_rate_min_hz': Field(float, unit='Hz', range=(0.0, None)),
        'control_nodes': Field(list, item=Field(str), doc='nodes that must publish a healthy /flap/control/status'),
    },
    'calibrate': {
        'servo_steps_us': Field(list, item=Field(float, unit='us', range=(500, 2500))),
        'motor_steps_us': Field(list, item=Field(float, unit='us', range=(500, 2500))),
        'motor_limit_us': Field(float, unit='us', range=(500, 2500),
                                doc='the motor is never stepped further from its stop than this pulse'),
        'settle_s': Field(float, unit='s', range=(0.0, 60.0), doc='each step is held this long before asking'),
        'min_points': Field(int, range=(2, None)),
        'max_relative_residual': Field(float, range=(0.0, 1.0), doc='RMS residual / measured span, at most'),
        'servo_us_per_unit_range': Field(list, item=Field(float, range=(1e-6, None)), length=2,
                                         doc='plausible fitted servo slopes, us/rad'),
        'motor_us_per_unit_range': Field(list, item=Field(float, range=(1e-6, None)), length=2,
                                         doc='plausible fitted motor slopes, us/Hz'),
        'servo_abs_max_rad': Field(float, unit='rad', range=(1e-6, None),
                                   doc='a measured servo angle beyond this is absurd'),
        'bridge_wait_s': Field(float, unit='s', range=(0.0, 30.0),
                               doc='listen this long for a running bridge before stepping'),
    },
}


def check_safe(cfg: dict, source: str) -> dict:
    """Refuse a validated config whose channel map could command throttle while disarmed or in
    failsafe, or that drives no motor joint. Raises ConfigError (one line: file, key, value, fix)."""
    joints = cfg['channels']['joints']
    key = f'bridge.channels.joints.{JOINT_FLAP_FREQUENCY}'
    if JOINT_FLAP_FREQUENCY not in joints:
        raise ConfigError(f'{source}: key bridge.channels.joints: value {sorted(joints)} has no '
                          f'{JOINT_FLAP_FREQUENCY!r} joint, so the motor channel would carry '
                          f'channels.unused_us ({cfg["channels"]["unused_us"]} us) unchecked. Fix: add a '
                          f'{JOINT_FLAP_FREQUENCY} joint for the motor channel, with failsafe_us at motor stop')
    m = joints[JOINT_FLAP_FREQUENCY]
    sign = -1.0 if m['inverted'] else 1.0
    stop_us = m['neutral_us']                              # 0 Hz
    fs = stop_us if m['failsafe_us'] is None else m['failsafe_us']
    f_fs = (fs - stop_us) / (sign * m['us_per_unit'])
    if f_fs > 0.0:
        what = 'failsafe_us' if m['failsafe_us'] is not None else 'neutral_us'
        raise ConfigError(f'{source}: key {key}.{what}: value {fs} commands {f_fs:.2f} Hz of throttle whenever '
                          f'disarmed or in failsafe. Fix: set failsafe_us to the motor stop pulse {stop_us} us '
                          f'(the pulse at 0 Hz, neutral_us), or fix inverted/neutral_us if the stop is elsewhere')
    if not m['min_us'] <= stop_us <= m['max_us']:
        raise ConfigError(f'{source}: key {key}.neutral_us: value {stop_us} (motor stop) outside '
                          f'[min_us, max_us] = [{m["min_us"]}, {m["max_us"]}], so the stop cannot be sent. '
                          'Fix: widen the limits to include the stop pulse')
    return cfg


def load_bridge_config(path: str | os.PathLike | None = None, overrides: dict | None = None) -> dict:
    """Validated `bridge:` section of config/bridge.yaml (or of path).

    overrides: {'serial.port': '/dev/ttyACM0', ...} (dotted keys) applied before validation, so an
    override is checked like the file (a node parameter with a bad value names the key and the fix).
    """
    p = config_path(path or BRIDGE_CONFIG)
    if not overrides:
        return check_safe(load_config(p, SCHEMA, section='bridge'), str(p))
    data = read_yaml(p)
    if not isinstance(data, dict) or not isinstance(data.get('bridge'), dict):
        raise ConfigError(f'{p}: key \'bridge\': missing required section. Fix: add a top-level bridge: mapping')
    section = copy.deepcopy(data['bridge'])
    for dotted, value in overrides.items():
        d = section
        *parents, leaf = dotted.split('.')
        for k in parents:
            d = d.setdefault(k, {})
        d[leaf] = value
    source = f'{p} (with overrides {sorted(overrides)})'
    return check_safe(validate(section, SCHEMA, source, 'bridge'), source)
