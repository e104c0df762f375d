"""A bag read into numpy arrays, one `Series` per signal (times in s from the bag's first message).

Reads through flap_msgs_py.bag (the project's one bag reader), so a malformed file raises its
`BagError` and a file cut by kill -9 reads up to its last complete chunk. Topics are those of
flap_msgs_py.contract; a bag may hold any subset (a real flight has no aero topics, an attitude task
no position setpoints). Per-strip aero elements (large) are not loaded here: `read_elements` reads
them for chosen instants only.

Time axis: each sample's header stamp (its log time when it has no header or a zero stamp: the sim
clock for simulator bags, record_time_stamp for imported flights), minus the log time of the bag's
first message; series are sorted by it. `times_ns` keeps every message's log time, `stamps_ns` its
sample time read from its bytes (flap_tools.analysis.rates), on which rates and gaps are measured. Setpoint layouts
(trajectory_msgs/MultiDOFJointTrajectory, first point, first transform): position setpoint
translation = p_d (m, world), velocities[0].linear = v_d, accelerations[0].linear = a_d; attitude
setpoint rotation = R_d, velocities[0].angular = Omega_d (rad/s body), accelerations[0].angular =
Omega_d_dot. A setpoint the reference node published before its first pose (the task not started:
points[0].time_from_start, the age of the pose it names, reaches back before the bag's t = 0) is
skipped: its p_d is the task's start relative to the origin, not to the robot's start point.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import NS_PER_S, quaternion_msg_to_rot, stamp_to_ns

def _sample_time_ns(msg, log_ns: int, stamped: dict, topic: str) -> int:
    """When a sample was taken: its header stamp, or its log time when it has no header. A zero stamp
    is taken as t = 0 on the project's own topics (flap_msgs_py.contract: their publishers stamp
    every message; the simulator's first samples are stamped 0) and on a topic that has carried a
    nonzero stamp; elsewhere (an unstamped foreign publisher) the log time stands in. Over DDS the
    recorder logs a message at its arrival on the recorder's clock, up to tens of ms after (or,
    under /clock, before) its stamp; the stamp is what the simulator and the controllers used, so
    series built on it line up across topics and match the embedded runner's bags, which log every
    message at its stamp."""
    header = getattr(msg, 'header', None)
    if header is None:
        return log_ns
    stamp = stamp_to_ns(header.stamp)
    if stamp != 0:
        stamped[topic] = True
        return stamp
    return 0 if (topic in C.TOPICS_BY_NAME or stamped.get(topic) or log_ns == 0) else log_ns


def _time_order(t_list) -> np.ndarray:
    """Indices that sort a series by sample time (stable: arrival order among equal stamps)."""
    return np.argsort(np.asarray(t_list, dtype=np.int64), kind='stable')


def _before_task_start(msg) -> bool:
    """True for a setpoint published before the reference node saw a pose (flap_control.messages
    .setpoint_msg: its pose age is its stamp + 1 ns, i.e. it names no pose)."""
    return stamp_to_ns(msg.points[0].time_from_start) > stamp_to_ns(msg.header.stamp)


#: Name of the side file `flap import` writes into a bag folder (source, segments, sample counts).
IMPORT_REPORT = 'import_report.json'


@dataclass
class Series:
    """Samples of one signal: t_s (n,) seconds from the bag's first message; fields by name."""

    t_s: np.ndarray
    data: dict = field(default_factory=dict)

    def __getitem__(self, key):
        return self.data[key]

    def __len__(self):
        return int(self.t_s.size)


@dataclass
class RunData:
    """Everything `flap analyze` needs from one bag."""

    path: Path                     # the .mcap file
    folder: Path                   # the bag folder
    t0_ns: int                     # log time of the first message
    duration_s: float
    topics: dict                   # {name: type}
    times_ns: dict                 # {topic: (n,) int64 log times}, for rate statistics
    series: dict                   # {name: Series}: pose, imu, imu_filtered, att_sp, pos_sp, torque,
                                   # thrust, wrench, odom, eso, ground_truth, induced
    commands: dict                 # {joint: Series with 'value'} from /flap/actuators/command
    joint_states: dict             # {joint: Series with 'position'} from /flap/joint_states
    import_report: dict | None     # flap import's side file, for real flights
    truncated: bool = False        # the file had no summary (writer killed): read up to its last chunk
    stamps_ns: dict = field(default_factory=dict)   # {topic: (n,) int64 sample times}, for rate statistics
    publishers: dict = field(default_factory=dict)  # {topic: publishers the bag lists (offered QoS profiles)}
    diagnostic_levels: dict = field(default_factory=dict)   # {DiagnosticArray topic: {level name: statuses}}
    run_metadata: dict = field(default_factory=dict)        # what flew (flap_msgs_py.run_metadata), {} if unknown

    def has(self, name: str) -> bool:
        return name in self.series and len(self.series[name]) > 0


def bag_paths(path) -> tuple[Path, Path]:
    """(mcap file, bag folder) of a bag folder or an .mcap file; FileNotFoundError naming what is missing."""
    p = Path(path)
    if p.is_dir():
        files = sorted(p.glob('*.mcap'))
        if not files:
            raise FileNotFoundError(f'{p}: no .mcap file in this folder; give a bag folder or an .mcap file')
        return files[0], p
    if p.is_file():
        return p, p.parent
    raise FileNotFoundError(f'{p}: no such bag folder or .mcap file')


def _stack(rows, width):
    return np.asarray(rows, dtype=float).reshape(-1, width) if rows else np.zeros((0, width))


def _v3(v):
    return (v.x, v.y, v.z)


DECODED_TOPICS = frozenset((C.POSE.name, C.IMU.name, C.IMU_FILTERED.name, C.SETPOINT_ATTITUDE.name,
                            C.SETPOINT_POSITION.name, C.TORQUE_COMMAND.name, C.THRUST_COMMAND.name,
                            C.INDUCED_VELOCITY.name, C.ESO_DISTURBANCE.name, C.AERO_WRENCH.name, C.ODOM.name,
                            C.GROUND_TRUTH.name, C.ACTUATOR_COMMAND.name, C.JOINT_STATES.name))


def check_topic_types(path, topics: dict) -> None:
    """A topic of the contract that the bag holds with another message type is a BagError naming the
    file, the topic, its type and the expected one (the analysis could only misread it)."""
    from flap_msgs_py.bag import BagError
    from flap_msgs_py.bag.types import normalize_type
    for name in sorted(DECODED_TOPICS & set(topics)):
        want = C.TOPICS_BY_NAME[name].type
        got = normalize_type(str(topics[name]))
        if got != want:
            raise BagError(f'{path}: topic {name} has type {got}; flap analyze reads it as {want}. '
                           f'Fix: record {name} as {want} (flap_msgs_py.contract), or rename the topic in the bag')


DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'


def load_run(path) -> RunData:
    """Read a bag (folder or .mcap) into a RunData. Raises flap_msgs_py.bag.BagError on a bad file."""
    from flap_msgs_py.bag import open_bag

    from flap_tools.analysis.rates import DIAGNOSTIC_LEVELS, sample_time_ns, sample_time_offset
    reader = open_bag(path)            # a folder through its metadata.yaml, or an .mcap file
    mcap_path = Path(reader.path)
    folder = mcap_path.parent
    info = reader.topic_info()
    topics = {n: t.type for n, t in info.items()}
    publishers = {n: max(1, len(t.offered_qos_profiles or [])) for n, t in info.items()}
    stamps: dict = {}
    levels: dict = {}
    check_topic_types(mcap_path, topics)
    acc: dict = {k: ([], []) for k in ('pose', 'imu', 'imu_filtered', 'att_sp', 'pos_sp', 'torque',
                                       'thrust', 'wrench', 'odom', 'eso', 'ground_truth', 'induced')}
    cmd: dict = {}
    js: dict = {}
    times: dict = {}
    stamped: dict = {}                 # topic -> a nonzero header stamp was seen (see _sample_time_ns)
    t0 = None

    def add(name, t_ns, row):
        acc[name][0].append(t_ns)
        acc[name][1].append(row)

    for topic, type_name, t_ns, data in reader.raw_messages():
        t_ns = int(t_ns)
        if t0 is None or t_ns < t0:
            t0 = t_ns if t0 is None else min(t0, t_ns)
        times.setdefault(topic, []).append(t_ns)
        stamps.setdefault(topic, []).append(sample_time_ns(data, sample_time_offset(type_name), t_ns))
        if type_name == DIAGNOSTIC_ARRAY:
            lv = levels.setdefault(topic, {})
            for status in reader.decode(topic, type_name, t_ns, data).status:
                name = DIAGNOSTIC_LEVELS.get(int.from_bytes(bytes(status.level), 'little'), str(status.level))
                lv[name] = lv.get(name, 0) + 1
        if topic not in DECODED_TOPICS:      # only counted (rates); per-strip clouds: read_elements
            continue
        msg = reader.decode(topic, type_name, t_ns, data)
        t_ns = _sample_time_ns(msg, t_ns, stamped, topic)
        if topic == C.POSE.name:
            p = msg.pose.position
            add('pose', t_ns, (p.x, p.y, p.z) + tuple(quaternion_msg_to_rot(msg.pose.orientation).ravel()))
        elif topic in (C.IMU.name, C.IMU_FILTERED.name):
            name = 'imu' if topic == C.IMU.name else 'imu_filtered'
            add(name, t_ns, _v3(msg.angular_velocity) + _v3(msg.linear_acceleration))
        elif topic == C.SETPOINT_ATTITUDE.name:
            if not msg.points or not msg.points[0].transforms or _before_task_start(msg):
                continue
            pt = msg.points[0]
            Rd = quaternion_msg_to_rot(pt.transforms[0].rotation).ravel()
            w = _v3(pt.velocities[0].angular) if pt.velocities else (0.0, 0.0, 0.0)
            wd = _v3(pt.accelerations[0].angular) if pt.accelerations else (0.0, 0.0, 0.0)
            add('att_sp', t_ns, tuple(Rd) + w + wd)
        elif topic == C.SETPOINT_POSITION.name:
            if not msg.points or not msg.points[0].transforms or _before_task_start(msg):
                continue
            pt = msg.points[0]
            pd = _v3(pt.transforms[0].translation)
            vd = _v3(pt.velocities[0].linear) if pt.velocities else (0.0, 0.0, 0.0)
            ad = _v3(pt.accelerations[0].linear) if pt.accelerations else (0.0, 0.0, 0.0)
            add('pos_sp', t_ns, pd + vd + ad)
        elif topic == C.TORQUE_COMMAND.name:
            add('torque', t_ns, _v3(msg.vector))
        elif topic == C.THRUST_COMMAND.name:
            add('thrust', t_ns, _v3(msg.vector))
        elif topic == C.INDUCED_VELOCITY.name:
            add('induced', t_ns, _v3(msg.vector))
        elif topic == C.ESO_DISTURBANCE.name:
            add('eso', t_ns, _v3(msg.vector))
        elif topic == C.AERO_WRENCH.name:
            add('wrench', t_ns, _v3(msg.wrench.force) + _v3(msg.wrench.torque))
        elif topic in (C.ODOM.name, C.GROUND_TRUTH.name):
            p = msg.pose.pose.position
            row = (p.x, p.y, p.z) + _v3(msg.twist.twist.linear) + tuple(
                quaternion_msg_to_rot(msg.pose.pose.orientation).ravel()) + _v3(msg.twist.twist.angular)
            add('odom' if topic == C.ODOM.name else 'ground_truth', t_ns, row)
        elif topic == C.ACTUATOR_COMMAND.name:
            for n, v in zip(msg.name, msg.position):
                cmd.setdefault(n, ([], []))
                cmd[n][0].append(t_ns)
                cmd[n][1].append(float(v))
        elif topic == C.JOINT_STATES.name:
            for n, v in zip(msg.name, msg.position):
                js.setdefault(n, ([], []))
                js[n][0].append(t_ns)
                js[n][1].append(float(v))
    if t0 is None:
        t0 = 0

    def ts(lst):
        return (np.asarray(lst, dtype=np.int64) - t0) / NS_PER_S

    series = {}
    layouts = {
        'pose': (12, lambda a: {'p': a[:, 0:3], 'R': a[:, 3:12].reshape(-1, 3, 3)}),
        'imu': (6, lambda a: {'omega': a[:, 0:3], 'acc': a[:, 3:6]}),
        'imu_filtered': (6, lambda a: {'omega': a[:, 0:3], 'acc': a[:, 3:6]}),
        'att_sp': (15, lambda a: {'R_d': a[:, 0:9].reshape(-1, 3, 3), 'Omega_d': a[:, 9:12],
                                  'Omega_d_dot': a[:, 12:15]}),
        'pos_sp': (9, lambda a: {'p_d': a[:, 0:3], 'v_d': a[:, 3:6], 'a_d': a[:, 6:9]}),
        'torque': (3, lambda a: {'tau': a}),
        'thrust': (3, lambda a: {'u_t': a}),
        'induced': (3, lambda a: {'u_i': a}),
        'eso': (3, lambda a: {'z': a}),
        'wrench': (6, lambda a: {'force': a[:, 0:3], 'torque': a[:, 3:6]}),
        'odom': (18, lambda a: {'p': a[:, 0:3], 'v': a[:, 3:6], 'R': a[:, 6:15].reshape(-1, 3, 3),
                                'omega': a[:, 15:18]}),
        'ground_truth': (18, lambda a: {'p': a[:, 0:3], 'v': a[:, 3:6], 'R': a[:, 6:15].reshape(-1, 3, 3),
                                        'omega': a[:, 15:18]}),
    }
    for name, (width, split) in layouts.items():
        t_list, rows = acc[name]
        if rows:
            order = _time_order(t_list)
            series[name] = Series(ts(t_list)[order], split(_stack(rows, width)[order]))
    def sorted_series(t, v, key):
        order = _time_order(t)
        return Series(ts(t)[order], {key: np.asarray(v)[order]})

    commands = {n: sorted_series(t, v, 'value') for n, (t, v) in cmd.items()}
    joint_states = {n: sorted_series(t, v, 'position') for n, (t, v) in js.items()}
    times_ns = {k: np.asarray(v, dtype=np.int64) for k, v in times.items()}
    stamps_ns = {k: np.asarray(v, dtype=np.int64) for k, v in stamps.items()}
    t_end = max((int(v.max()) for v in times_ns.values() if v.size), default=t0)
    report = None
    rp = folder / IMPORT_REPORT
    if rp.is_file():
        try:
            report = json.loads(rp.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f'{rp}: not valid JSON ({exc}); re-run `flap import` to rewrite it') from None
    return RunData(path=mcap_path, folder=folder, t0_ns=int(t0), duration_s=(t_end - t0) / NS_PER_S,
                   topics=topics, times_ns=times_ns, series=series, commands=commands,
                   joint_states=joint_states, import_report=report,
                   truncated=bool(getattr(reader, 'truncated', False)), stamps_ns=stamps_ns,
                   publishers=publishers, diagnostic_levels=levels, run_metadata=reader.run_metadata())


def hold(t_src: np.ndarray, values: np.ndarray, t_query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order hold: values of the last sample at or before each query time.

    Returns (values at t_query, valid mask): queries before the first sample are invalid.
    """
    t_src = np.asarray(t_src, dtype=float)
    idx = np.searchsorted(t_src, np.asarray(t_query, dtype=float), side='right') - 1
    valid = idx >= 0
    return np.asarray(values)[np.clip(idx, 0, None)], valid


def read_elements(path, times_s=None, span_s=None, t0_ns: int | None = None):
    """Per-strip aero elements (/flap/aero/elements, PointCloud2) as numpy structured arrays.

    times_s: instants (s from t0) -> for each, the message nearest in time; span_s: (start, end) ->
    every message inside. Returns a list of (t_s, structured array with the cloud's fields).
    """
    from flap_msgs_py.bag import open_bag
    mcap_path, _ = bag_paths(path)
    reader = open_bag(mcap_path)
    if C.AERO_ELEMENTS.name not in dict(reader.topics()):
        return []
    if t0_ns is None:
        t0_ns = min((int(t) for _, t, _ in _first(reader)), default=0)
    out = []
    wanted = None if times_s is None else sorted(float(t) for t in times_s)
    best: dict = {}
    for _, t_ns, msg in reader.messages(topics=[C.AERO_ELEMENTS.name]):
        t = (int(t_ns) - t0_ns) / NS_PER_S
        if span_s is not None:
            if span_s[0] <= t <= span_s[1]:
                out.append((t, cloud_to_array(msg)))
            elif t > span_s[1]:
                break
        elif wanted is not None:
            for i, tw in enumerate(wanted):
                if i not in best or abs(t - tw) < abs(best[i][0] - tw):
                    best[i] = (t, msg)
            if t > wanted[-1] + 1.0 and len(best) == len(wanted):
                break
    if wanted is not None:
        out = [(best[i][0], cloud_to_array(best[i][1])) for i in sorted(best)]
    return out


def _first(reader):
    for item in reader.messages():
        yield item
        return


_PF_DTYPES = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}


def cloud_to_array(msg) -> np.ndarray:
    """sensor_msgs/PointCloud2 -> numpy structured array (one row per point, fields by name)."""
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in _PF_DTYPES:
            raise ValueError(f'PointCloud2 field {f.name!r} has unknown datatype {f.datatype}')
        names.append(f.name)
        base = ('>' if msg.is_bigendian else '<') + _PF_DTYPES[f.datatype]
        formats.append(base if f.count <= 1 else (base, (f.count,)))
        offsets.append(f.offset)
    dt = np.dtype({'names': names, 'formats': formats, 'offsets': offsets, 'itemsize': msg.point_step})
    n = int(msg.width) * int(msg.height)
    return np.frombuffer(bytes(msg.data), dtype=dt, count=n).copy()
