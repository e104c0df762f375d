"""Fast CDR encoders for the simulator's fixed-layout, high-rate messages (embedded runner's bag path).

Building an rclpy message and serializing it costs tens of microseconds; these struct-based encoders
write the same bytes (little-endian XCDR1, 4-byte encapsulation header, alignment counted after the
header, strings as uint32 length incl. NUL + bytes + NUL) in a few. Each returns a `Serialized`
(type name, bytes) that BagWriter.write_serialized takes. tests/sim/test_cdr.py checks every encoder
byte for byte against rclpy's serialize_message (cut to flap_msgs_py.cdr.size.cdr_size).

Types: rosgraph_msgs/Clock, geometry_msgs/PoseStamped, sensor_msgs/Imu (zero covariances),
geometry_msgs/WrenchStamped, geometry_msgs/Vector3Stamped, nav_msgs/Odometry (zero covariances),
geometry_msgs/TransformStamped, std_msgs/String, sensor_msgs/JointState, sensor_msgs/PointCloud2.
"""
from __future__ import annotations

import struct
from functools import lru_cache
from typing import NamedTuple

_ENCAP = b'\x00\x01\x00\x00'
_NS = 1_000_000_000
_TIME = struct.Struct('<iI')
_ZERO9 = b'\x00' * 72
_ZERO36 = b'\x00' * 288
_D3 = struct.Struct('<3d')
_D4 = struct.Struct('<4d')
_D7 = struct.Struct('<7d')


class Serialized(NamedTuple):
    """CDR bytes of one message: type_name 'pkg/msg/Type', data."""
    type_name: str
    data: bytes


@lru_cache(maxsize=64)
def _string(s: str, offset: int) -> tuple[bytes, int]:
    """CDR string at `offset` (after the header), padded so the next field may align to 8: (bytes, new offset)."""
    raw = s.encode() + b'\x00'
    pad_len = (-offset) % 4
    out = b'\x00' * pad_len + struct.pack('<I', len(raw)) + raw
    return out, offset + len(out)


@lru_cache(maxsize=64)
def _header_tail(frame_id: str) -> bytes:
    """frame_id of a std_msgs/Header after its 8-byte stamp, padded to the next 8-byte boundary."""
    s, off = _string(frame_id, 8)
    return s + b'\x00' * ((-off) % 8)


def _header(t_ns: int, frame_id: str) -> bytes:
    t_ns = int(t_ns)
    return _TIME.pack(t_ns // _NS, t_ns % _NS) + _header_tail(frame_id)


def clock(t_ns: int) -> Serialized:
    t_ns = int(t_ns)
    return Serialized('rosgraph_msgs/msg/Clock', _ENCAP + _TIME.pack(t_ns // _NS, t_ns % _NS))


def pose_stamped(t_ns: int, frame_id: str, p, q_xyzw) -> Serialized:
    return Serialized('geometry_msgs/msg/PoseStamped', _ENCAP + _header(t_ns, frame_id) + _D7.pack(
        float(p[0]), float(p[1]), float(p[2]), float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]), float(q_xyzw[3])))


def imu(t_ns: int, frame_id: str, q_xyzw, gyro, acc) -> Serialized:
    return Serialized('sensor_msgs/msg/Imu', b''.join((
        _ENCAP, _header(t_ns, frame_id),
        _D4.pack(float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]), float(q_xyzw[3])), _ZERO9,
        _D3.pack(float(gyro[0]), float(gyro[1]), float(gyro[2])), _ZERO9,
        _D3.pack(float(acc[0]), float(acc[1]), float(acc[2])), _ZERO9)))


def wrench_stamped(t_ns: int, frame_id: str, force, torque) -> Serialized:
    return Serialized('geometry_msgs/msg/WrenchStamped', _ENCAP + _header(t_ns, frame_id) + _D3.pack(
        float(force[0]), float(force[1]), float(force[2])) + _D3.pack(float(torque[0]), float(torque[1]), float(torque[2])))


def vector3_stamped(t_ns: int, frame_id: str, v) -> Serialized:
    return Serialized('geometry_msgs/msg/Vector3Stamped', _ENCAP + _header(t_ns, frame_id) + _D3.pack(
        float(v[0]), float(v[1]), float(v[2])))


@lru_cache(maxsize=64)
def _odom_tail(frame_id: str, child: str) -> bytes:
    head, off = _string(frame_id, 8)
    ch, off2 = _string(child, off)
    return head + ch + b'\x00' * ((-off2) % 8)


def odometry(t_ns: int, frame_id: str, child_frame_id: str, p, q_xyzw, v_body, w_body) -> Serialized:
    t_ns = int(t_ns)
    return Serialized('nav_msgs/msg/Odometry', b''.join((
        _ENCAP, _TIME.pack(t_ns // _NS, t_ns % _NS), _odom_tail(frame_id, child_frame_id),
        _D7.pack(float(p[0]), float(p[1]), float(p[2]), float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]),
                 float(q_xyzw[3])), _ZERO36,
        _D3.pack(float(v_body[0]), float(v_body[1]), float(v_body[2])),
        _D3.pack(float(w_body[0]), float(w_body[1]), float(w_body[2])), _ZERO36)))


def transform_stamped(t_ns: int, frame_id: str, child_frame_id: str, p, q_xyzw) -> Serialized:
    """geometry_msgs/TransformStamped: child_frame_id's frame in frame_id (translation p, rotation q)."""
    t_ns = int(t_ns)
    return Serialized('geometry_msgs/msg/TransformStamped', b''.join((
        _ENCAP, _TIME.pack(t_ns // _NS, t_ns % _NS), _odom_tail(frame_id, child_frame_id),
        _D7.pack(float(p[0]), float(p[1]), float(p[2]), float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]),
                 float(q_xyzw[3])))))


def string(text: str) -> Serialized:
    """std_msgs/String."""
    raw = text.encode() + b'\x00'
    return Serialized('std_msgs/msg/String', _ENCAP + struct.pack('<I', len(raw)) + raw)


@lru_cache(maxsize=16)
def _joint_names_block(frame_id: str, names: tuple) -> tuple[bytes, int]:
    """Header frame_id + the name sequence, and the offset after it (relative to the data start)."""
    head, off = _string(frame_id, 8)
    out = [head]
    pad = (-off) % 4
    out.append(b'\x00' * pad + struct.pack('<I', len(names)))
    off += pad + 4
    for n in names:
        s, off = _string(n, off)
        out.append(s)
    return b''.join(out), off


def _double_seq(values, off: int) -> tuple[bytes, int]:
    n = len(values)
    pad = (-off) % 4
    out = b'\x00' * pad + struct.pack('<I', n)
    off += pad + 4
    if n:
        pad8 = (-off) % 8
        out += b'\x00' * pad8 + struct.pack(f'<{n}d', *values)
        off += pad8 + 8 * n
    return out, off


def joint_state(t_ns: int, frame_id: str, names, position, velocity=(), effort=()) -> Serialized:
    """sensor_msgs/JointState (names a tuple of str; position/velocity/effort sequences of float)."""
    t_ns = int(t_ns)
    block, off = _joint_names_block(frame_id, tuple(names))
    parts = [_ENCAP, _TIME.pack(t_ns // _NS, t_ns % _NS), block]
    for seq in (position, velocity, effort):
        b, off = _double_seq([float(v) for v in seq], off)
        parts.append(b)
    return Serialized('sensor_msgs/msg/JointState', b''.join(parts))


@lru_cache(maxsize=8)
def _pointcloud_head(frame_id: str, field_names: tuple, width: int) -> tuple[bytes, int]:
    """PointCloud2 after the stamp up to (not including) `data`: frame_id, height=1, width, float32
    fields, is_bigendian, point_step, row_step; and the offset where the data length goes."""
    head, off = _string(frame_id, 8)
    out = [head]
    pad = (-off) % 4
    out.append(b'\x00' * pad + struct.pack('<III', 1, width, len(field_names)))
    off += pad + 12
    for i, name in enumerate(field_names):
        s, off = _string(name, off)                   # PointField: name, offset, datatype, count
        out.append(s)
        pad = (-off) % 4
        out.append(b'\x00' * pad + struct.pack('<I', 4 * i))
        off += pad + 4
        out.append(struct.pack('<B', 7))              # FLOAT32
        off += 1
        pad = (-off) % 4
        out.append(b'\x00' * pad + struct.pack('<I', 1))
        off += pad + 4
    out.append(b'\x00')                               # is_bigendian = false
    off += 1
    point_step = 4 * len(field_names)
    pad = (-off) % 4
    out.append(b'\x00' * pad + struct.pack('<II', point_step, point_step * width))
    off += pad + 8
    return b''.join(out), off


def pointcloud2_float32(t_ns: int, frame_id: str, field_names: tuple, data_f32) -> Serialized:
    """sensor_msgs/PointCloud2 of one row of `width` points, each `len(field_names)` little-endian
    float32 fields in order (data_f32: C-contiguous float32 array (width, n_fields)); is_dense true."""
    t_ns = int(t_ns)
    width = int(data_f32.shape[0])
    head, off = _pointcloud_head(frame_id, tuple(field_names), width)
    raw = data_f32.tobytes()
    pad = (-off) % 4
    return Serialized('sensor_msgs/msg/PointCloud2', b''.join((
        _ENCAP, _TIME.pack(t_ns // _NS, t_ns % _NS), head, b'\x00' * pad, struct.pack('<I', len(raw)), raw, b'\x01')))


# ---------------------------------------------------------------- rclpy messages of a few types -> bytes
class _Writer:
    """CDR body with its offset (alignment counted after the encapsulation header)."""

    __slots__ = ('parts', 'off')

    def __init__(self):
        self.parts = [_ENCAP]
        self.off = 0

    def _align(self, n: int) -> None:
        pad = (-self.off) % n
        if pad:
            self.parts.append(b'\x00' * pad)
            self.off += pad

    def raw(self, b: bytes) -> None:
        self.parts.append(b)
        self.off += len(b)

    def u32(self, v: int) -> None:
        self._align(4)
        self.raw(struct.pack('<I', v))

    def time(self, t) -> None:                      # builtin_interfaces Time / Duration
        self._align(4)
        self.raw(_TIME.pack(t.sec, t.nanosec))

    def string(self, s: str) -> None:
        b = s.encode() + b'\x00'
        self.u32(len(b))
        self.raw(b)

    def doubles(self, values) -> None:
        if len(values):
            self._align(8)
            self.raw(struct.pack(f'<{len(values)}d', *values))

    def double_seq(self, values) -> None:
        self.u32(len(values))
        self.doubles(values)

    def header(self, h) -> None:
        self.time(h.stamp)
        self.string(h.frame_id)

    def bytes(self) -> bytes:
        return b''.join(self.parts)


def _v3(v) -> tuple:
    return (v.x, v.y, v.z)


def _q4(q) -> tuple:
    return (q.x, q.y, q.z, q.w)


def _enc_vector3_stamped(w: _Writer, m) -> None:
    w.header(m.header)
    w.doubles(_v3(m.vector))


def _enc_imu(w: _Writer, m) -> None:
    w.header(m.header)
    w.doubles(_q4(m.orientation) + tuple(m.orientation_covariance) + _v3(m.angular_velocity)
              + tuple(m.angular_velocity_covariance) + _v3(m.linear_acceleration)
              + tuple(m.linear_acceleration_covariance))


def _enc_odometry(w: _Writer, m) -> None:
    w.header(m.header)
    w.string(m.child_frame_id)
    p = m.pose.pose
    t = m.twist.twist
    w.doubles(_v3(p.position) + _q4(p.orientation) + tuple(m.pose.covariance) + _v3(t.linear) + _v3(t.angular)
              + tuple(m.twist.covariance))


def _enc_joint_state(w: _Writer, m) -> None:
    w.header(m.header)
    w.u32(len(m.name))
    for n in m.name:
        w.string(n)
    w.double_seq(m.position)
    w.double_seq(m.velocity)
    w.double_seq(m.effort)


def _enc_multi_dof_trajectory(w: _Writer, m) -> None:
    w.header(m.header)
    w.u32(len(m.joint_names))
    for n in m.joint_names:
        w.string(n)
    w.u32(len(m.points))
    for pt in m.points:
        w.u32(len(pt.transforms))
        for tf in pt.transforms:
            w.doubles(_v3(tf.translation) + _q4(tf.rotation))
        for seq in (pt.velocities, pt.accelerations):
            w.u32(len(seq))
            for tw in seq:
                w.doubles(_v3(tw.linear) + _v3(tw.angular))
        w.time(pt.time_from_start)


_ENCODERS = {
    ('geometry_msgs.msg._vector3_stamped', 'Vector3Stamped'): ('geometry_msgs/msg/Vector3Stamped', _enc_vector3_stamped),
    ('sensor_msgs.msg._imu', 'Imu'): ('sensor_msgs/msg/Imu', _enc_imu),
    ('nav_msgs.msg._odometry', 'Odometry'): ('nav_msgs/msg/Odometry', _enc_odometry),
    ('sensor_msgs.msg._joint_state', 'JointState'): ('sensor_msgs/msg/JointState', _enc_joint_state),
    ('trajectory_msgs.msg._multi_dof_joint_trajectory', 'MultiDOFJointTrajectory'):
        ('trajectory_msgs/msg/MultiDOFJointTrajectory', _enc_multi_dof_trajectory),
}
_ENCODER_OF_CLASS: dict = {}


def encode(msg) -> Serialized | None:
    """The CDR bytes of an rclpy message of the types a control stack publishes (Vector3Stamped, Imu,
    Odometry, JointState, MultiDOFJointTrajectory), as rclpy + flap_msgs_py.cdr.size.exact_cdr writes them;
    None for any other type (write it with BagWriter.write)."""
    cls = type(msg)
    enc = _ENCODER_OF_CLASS.get(cls)
    if enc is None:
        enc = _ENCODER_OF_CLASS[cls] = _ENCODERS.get((cls.__module__, cls.__name__), (None, None))
    name, fn = enc
    if fn is None:
        return None
    w = _Writer()
    fn(w, msg)
    return Serialized(name, w.bytes())
