"""`flap import FILE.mat --out DIR`: the authors' flight-log format (docs/model.md section 6) -> our bag layout.

Each .mat row is one sample of the authors' ground-station loop (~50 Hz, rows are sometimes logged
twice with the same stamp; every row is kept, with its own stamp). Log time and header stamps are
record_time_stamp (s) as integer ns. Topics written (flap_msgs_py.contract):

| topic | from | notes |
|---|---|---|
| /flap/pose (PoseStamped, world) | record_p (m), record_Flapper_att (R body->world) | R projected to SO(3) (SVD) where the log's matrix is not a rotation; counted |
| /flap/imu (Imu, body) | record_Angle_vel (rad/s), orientation from R | no accelerometer in the log: linear_acceleration_covariance[0] = -1 (ROS: not provided) |
| /flap/setpoint/position | record_p_d (m) | velocities/accelerations not logged: left empty |
| /flap/setpoint/attitude | record_R_d | Omega_d not logged: left empty (attitude hold, Omega_d = 0) |
| /flap/actuators/command (JointState) | record_Output_channel_data (PWM us) | through the bridge's inverse channel map (ChannelMap.from_us) |
| /flap/odom (Odometry, world) | record_Observer_p, record_Observer_v | ESO position and velocity |
| /flap/eso/disturbance (Vector3Stamped) | record_Observer_z | ESO lumped disturbance |
| /flap/control/thrust (Vector3Stamped) | record_u_t (m/s^2, world) | trajectory controller's virtual input |

Beside the bag, `import_report.json` states the source, sample counts, the airborne segments (s
from the first message: altitude above `min_altitude_m` and the motor channel not at its stop pulse,
config/analysis.yaml airborne), the rotation matrices that had to be projected, and the command
limits (the PWM limits through the inverse map), which `flap analyze` uses for saturation.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from flap_msgs_py.errors import UserError

REQUIRED_FIELDS = ('record_time_stamp', 'record_p', 'record_Flapper_att', 'record_Angle_vel', 'record_p_d',
                   'record_R_d', 'record_Output_channel_data', 'record_Observer_p', 'record_Observer_v',
                   'record_Observer_z', 'record_u_t')
IMPORT_REPORT = 'import_report.json'   # the same name flap_tools.analysis.runlog reads


class FlightLogError(UserError, ValueError):
    """The .mat file is not a flight log of the expected format (names the field and the fix)."""


def load_flight_mat(path) -> dict:
    """Read an authors' flight log (.mat, MATLAB v5) into arrays with checked shapes.

    Returns {'t_s': (n,), 'p': (n,3) m, 'R': (n,3,3), 'omega': (n,3) rad/s, 'p_d': (n,3), 'R_d': (n,3,3),
    'pwm_us': (n,4), 'eso_p', 'eso_v', 'eso_z', 'u_t': (n,3), 'com': (n,4) or None}.
    """
    from scipy.io import loadmat
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'{path}: no such flight log')
    try:
        raw = loadmat(str(path))
    except Exception as exc:  # noqa: BLE001 - scipy raises several types for a bad file
        raise FlightLogError(f'{path}: not a MATLAB .mat file scipy can read ({exc}); '
                           f'give one of the authors\' flight logs (docs/model.md section 6)') from None
    missing = [f for f in REQUIRED_FIELDS if f not in raw]
    if missing:
        raise FlightLogError(f'{path}: missing field(s) {missing}; a flight log has {list(REQUIRED_FIELDS)} '
                           f'(docs/model.md section 6)')
    def numbers(name):
        a = np.asarray(raw[name])
        if a.dtype.kind not in 'biuf':
            what = 'text' if a.dtype.kind in 'US' else f'{a.dtype} data'
            first = a.ravel()[0] if a.size else None
            raise FlightLogError(f'{path}: field {name!r} holds {what} (e.g. {str(first)!r}), not numbers. '
                                 f'Fix: store {name} as a numeric (double) array (docs/model.md section 6)')
        return a.astype(float)

    t = numbers('record_time_stamp').ravel()
    n = t.size

    def vec(name, width):
        a = numbers(name)
        if a.size != n * width:
            raise FlightLogError(f'{path}: field {name!r} has shape {a.shape}; expected {n} samples of {width} '
                               f'values (as record_time_stamp has {n} samples)')
        return a.reshape(n, width)

    def mat(name):
        a = numbers(name)
        if a.shape != (n, 3, 3):
            raise FlightLogError(f'{path}: field {name!r} has shape {a.shape}; expected ({n}, 3, 3)')
        return a

    if n == 0:
        raise FlightLogError(f'{path}: record_time_stamp is empty: nothing to import')
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise FlightLogError(f'{path}: record_time_stamp must be finite and non-decreasing')
    if t[0] < 0:
        raise FlightLogError(f'{path}: record_time_stamp starts at {t[0]} s; ROS time cannot be negative')
    return {'t_s': t, 'p': vec('record_p', 3), 'R': mat('record_Flapper_att'), 'omega': vec('record_Angle_vel', 3),
            'p_d': vec('record_p_d', 3), 'R_d': mat('record_R_d'), 'pwm_us': vec('record_Output_channel_data', 4),
            'eso_p': vec('record_Observer_p', 3), 'eso_v': vec('record_Observer_v', 3),
            'eso_z': vec('record_Observer_z', 3), 'u_t': vec('record_u_t', 3),
            'com': vec('record_com', 4) if 'record_com' in raw else None}


def channel_map():
    """The bridge's channel map (config/bridge.yaml) with its inverse `from_us`."""
    from flap_bridge.channel_map import ChannelMap
    return ChannelMap.from_config()


def commands_from_pwm(cmap, pwm_us: np.ndarray) -> list[dict]:
    """{joint: value} (rad / Hz) per sample from the PWM channels through the inverse channel map."""
    return [dict(cmap.from_us([float(u) for u in row])) for row in pwm_us]


def airborne_segments(t_s: np.ndarray, z_m: np.ndarray, motor_on: np.ndarray, settings: dict) -> list[list[float]]:
    """[[start, end], ...] (s, on t_s's axis) where z > min_altitude_m and the motor is on.

    Runs shorter than merge_gap_s between two airborne runs are bridged; the last fall_trim_s of each
    segment (the fall) are cut; segments then shorter than min_duration_s are dropped
    (config/analysis.yaml airborne).
    """
    up = (np.asarray(z_m) > settings['min_altitude_m']) & np.asarray(motor_on, dtype=bool)
    segs = []
    i, n = 0, len(up)
    while i < n:
        if up[i]:
            j = i
            while j + 1 < n and up[j + 1]:
                j += 1
            segs.append([float(t_s[i]), float(t_s[j])])
            i = j + 1
        else:
            i += 1
    merged = []
    for s in segs:
        if merged and s[0] - merged[-1][1] <= settings['merge_gap_s']:
            merged[-1][1] = s[1]
        else:
            merged.append(s)
    trim = settings.get('fall_trim_s', 0.0)
    merged = [[a, b - trim] for a, b in merged]
    return [s for s in merged if s[1] - s[0] >= settings['min_duration_s']]


def _traj_msg(t_ns, frame, translation=None, rotation=None):
    from geometry_msgs.msg import Transform
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
    from flap_msgs_py.conversions import np_to_vector3, ns_to_stamp, rot_to_quaternion_msg
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = frame
    tf = Transform()
    if translation is not None:
        tf.translation = np_to_vector3(translation)
    if rotation is not None:
        tf.rotation = rot_to_quaternion_msg(rotation)
    msg.points = [MultiDOFJointTrajectoryPoint(transforms=[tf])]
    return msg


FLIGHT_TASK = 'attitude_hold'      # the authors' flights hold the identity attitude


def controller_of(mat_path) -> str | None:
    """The attitude controller a flight log's file name names ('..._tau3.mat' -> 'tau3'), else None."""
    m = re.search(r'tau(\d)', Path(mat_path).name)
    return f'tau{m.group(1)}' if m else None


def import_flight(mat_path, out_dir, name: str | None = None, config=None) -> dict:
    """Convert one flight log into a bag folder `out_dir`; returns the import report (also saved)."""
    from geometry_msgs.msg import Vector3Stamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Imu

    from flap_tools.analysis.settings import analysis_config
    from flap_msgs_py.so3 import orthonormalize
    from flap_msgs_py import contract as C
    from flap_msgs_py.bag import BagWriter
    from flap_msgs_py.conversions import (make_joint_state, make_pose_stamped, np_to_point, np_to_vector3,
                                          ns_to_stamp, rot_to_quaternion_msg)

    cfg = analysis_config(config)
    d = load_flight_mat(mat_path)
    cmap = channel_map()
    cmds = commands_from_pwm(cmap, d['pwm_us'])
    n = d['t_s'].size
    t_ns = np.round(d['t_s'] * 1e9).astype(np.int64)
    tol = cfg['import']['rotation_tolerance']

    def fix(Rs):
        bad = []
        out = np.empty_like(Rs)
        for i, R in enumerate(Rs):
            dev = max(abs(np.linalg.det(R) - 1.0), float(np.linalg.norm(R.T @ R - np.eye(3))))
            if not np.all(np.isfinite(R)):
                raise FlightLogError(f'{mat_path}: non-finite rotation matrix at sample {i}')
            if dev > tol:
                bad.append(i)
            out[i] = orthonormalize(R)
        return out, bad

    R, bad_R = fix(d['R'])
    R_d, bad_Rd = fix(d['R_d'])
    out_dir = Path(out_dir)
    name = name or out_dir.name
    from flap_msgs_py.run_metadata import run_metadata
    meta = run_metadata('flap import', source='flight log', flight_log=Path(mat_path).name,
                        task=FLIGHT_TASK, attitude_controller=controller_of(mat_path))
    with BagWriter(out_dir, name=name, overwrite=True, run_metadata=meta) as bag:
        for i in range(n):
            t = int(t_ns[i])
            stamp = ns_to_stamp(t)
            bag.write(C.POSE.name, make_pose_stamped(t, C.FRAME_WORLD, d['p'][i], R[i]), t)
            imu = Imu()
            imu.header.stamp = stamp
            imu.header.frame_id = C.FRAME_IMU
            imu.orientation = rot_to_quaternion_msg(R[i])
            imu.angular_velocity = np_to_vector3(d['omega'][i])
            imu.linear_acceleration_covariance[0] = -1.0      # not in the log
            bag.write(C.IMU.name, imu, t)
            bag.write(C.SETPOINT_POSITION.name, _traj_msg(t, C.FRAME_WORLD, translation=d['p_d'][i]), t)
            bag.write(C.SETPOINT_ATTITUDE.name, _traj_msg(t, C.FRAME_WORLD, rotation=R_d[i]), t)
            bag.write(C.ACTUATOR_COMMAND.name, make_joint_state(t, cmds[i]), t)
            od = Odometry()
            od.header.stamp = stamp
            od.header.frame_id = C.FRAME_WORLD
            od.child_frame_id = C.FRAME_BODY
            od.pose.pose.position = np_to_point(d['eso_p'][i])
            od.pose.pose.orientation = rot_to_quaternion_msg(R[i])
            od.twist.twist.linear = np_to_vector3(d['eso_v'][i])
            bag.write(C.ODOM.name, od, t)
            for topic, key in ((C.ESO_DISTURBANCE.name, 'eso_z'), (C.THRUST_COMMAND.name, 'u_t')):
                v = Vector3Stamped()
                v.header.stamp = stamp
                v.header.frame_id = C.FRAME_WORLD
                v.vector = np_to_vector3(d[key][i])
                bag.write(topic, v, t)
        counts = bag.topic_counts()

    motor_on = motor_running(cmap, d['pwm_us'], cfg['airborne']['motor_stop_margin_us'])
    t_rel = d['t_s'] - d['t_s'][0]
    segs = airborne_segments(t_rel, d['p'][:, 2], motor_on, cfg['airborne'])
    report = {
        'source_file': str(Path(mat_path).resolve()),
        'controller': controller_of(mat_path),
        'task': FLIGHT_TASK,
        'samples': int(n),
        'topic_counts': counts,
        'first_stamp_s': float(d['t_s'][0]),
        'last_stamp_s': float(d['t_s'][-1]),
        'duplicate_stamps': int(np.sum(np.diff(t_ns) == 0)),
        'airborne_segments_s': segs,
        'airborne_rule': (f"altitude record_p z > {cfg['airborne']['min_altitude_m']} m and motor channel "
                          f"farther than {cfg['airborne']['motor_stop_margin_us']} us from its stop pulse; "
                          f"gaps <= {cfg['airborne']['merge_gap_s']} s bridged, segments < "
                          f"{cfg['airborne']['min_duration_s']} s dropped, the last {cfg['airborne']['fall_trim_s']} s "
                          f"(the fall) cut; times from the first message"),
        'invalid_rotations': {'record_Flapper_att': len(bad_R), 'record_R_d': len(bad_Rd),
                              'tolerance': tol, 'fix': 'projected to the nearest rotation (SVD)'},
        # stamps (s from the first message) of the samples whose logged R was not a rotation:
        # `flap analyze` leaves them out of the attitude metrics
        'invalid_rotation_times_s': sorted(set(float(t_rel[i]) for i in bad_R + bad_Rd)),
        'command_limits': command_limits(cmap),
        'not_imported': ['record_Sensor_data (raw QTM mm/deg, same pose as record_p)',
                         'record_com (normalised channel commands before the PWM scale)'],
    }
    (out_dir / IMPORT_REPORT).write_text(json.dumps(report, indent=2) + '\n')
    return report


def motor_running(cmap, pwm_us: np.ndarray, margin_us: float) -> np.ndarray:
    """True per sample where the motor channel is farther than margin_us from its stop pulse.

    The motor is the flap_frequency channel of the map; its stop pulse is its failsafe pulse.
    """
    from flap_msgs_py.contract import JOINT_FLAP_FREQUENCY
    spec = cmap.specs[JOINT_FLAP_FREQUENCY]
    return np.abs(np.asarray(pwm_us, dtype=float)[:, spec.channel] - spec.failsafe_us) > margin_us


def command_limits(cmap) -> dict:
    """{joint: [low, high]}: each channel's PWM limits [min_us, max_us] through the inverse map."""
    return {j: sorted([s.us_to_value(s.min_us) + 0.0, s.us_to_value(s.max_us) + 0.0])
            for j, s in cmap.specs.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap import', description="authors' .mat flight log -> bag folder")
    ap.add_argument('mat', help='flight log (.mat, docs/model.md section 6)')
    ap.add_argument('--out', required=True, help='bag folder to write (DIR/DIR.mcap + metadata.yaml)')
    ap.add_argument('--name', default=None, help='bag file name (default: the folder name)')
    args = ap.parse_args(argv)
    try:
        rep = import_flight(args.mat, args.out, args.name)
    except (FlightLogError, FileNotFoundError) as exc:
        print(f'flap import: {exc}', file=sys.stderr)
        return 2
    segs = ', '.join(f'[{a:.2f}, {b:.2f}]' for a, b in rep['airborne_segments_s']) or 'none'
    print(f"imported {rep['samples']} samples ({rep['first_stamp_s']:.3f}..{rep['last_stamp_s']:.3f} s) "
          f"from {args.mat} -> {args.out}")
    print(f"airborne segments (s from the first message): {segs}")
    inv = rep['invalid_rotations']
    print(f"rotations projected to SO(3): record_Flapper_att {inv['record_Flapper_att']}, "
          f"record_R_d {inv['record_R_d']}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
