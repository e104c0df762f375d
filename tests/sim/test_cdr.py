"""The fast CDR encoders write what rclpy writes: same length as the exact CDR size, and decoding
gives the same message (rclpy leaves alignment padding uninitialised, so bytes are compared decoded;
our padding is zero)."""
import numpy as np
import pytest

from flap_msgs_py.cdr import encoders as cdr
from flap_msgs_py.cdr.size import cdr_size
from flap_msgs_py.conversions import make_pose_stamped, ns_to_stamp, np_to_vector3, quat_to_rot


class _Same:
    def __init__(self, msg):
        self.msg = msg

    def __eq__(self, data):
        from rclpy.serialization import deserialize_message
        return len(data) == cdr_size(self.msg) and deserialize_message(data, type(self.msg)) == self.msg


def _ser(msg):
    return _Same(msg)


@pytest.mark.parametrize('frame', ['world', 'imu_link', 'base_link', 'wing_LU', 'x', 'tail_horizontal'])
def test_encoders_match_rclpy(frame):
    from geometry_msgs.msg import TransformStamped, Vector3Stamped, WrenchStamped
    from std_msgs.msg import String
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu
    rng = np.random.default_rng(1)
    for _ in range(5):
        t = int(rng.integers(0, 10**12))
        p, v, w, f = rng.normal(size=(4, 3))
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        assert cdr.clock(t).data == _ser(Clock(clock=ns_to_stamp(t)))
        pose = make_pose_stamped(t, frame, p, quat_to_rot(q))
        qq = [pose.pose.orientation.x, pose.pose.orientation.y, pose.pose.orientation.z, pose.pose.orientation.w]
        assert cdr.pose_stamped(t, frame, p, qq).data == _ser(pose)
        m = Imu()
        m.header.stamp, m.header.frame_id = ns_to_stamp(t), frame
        m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = q
        m.angular_velocity, m.linear_acceleration = np_to_vector3(w), np_to_vector3(f)
        assert cdr.imu(t, frame, q, w, f).data == _ser(m)
        ws = WrenchStamped()
        ws.header.stamp, ws.header.frame_id = ns_to_stamp(t), frame
        ws.wrench.force, ws.wrench.torque = np_to_vector3(f), np_to_vector3(w)
        assert cdr.wrench_stamped(t, frame, f, w).data == _ser(ws)
        vs = Vector3Stamped()
        vs.header.stamp, vs.header.frame_id, vs.vector = ns_to_stamp(t), frame, np_to_vector3(v)
        assert cdr.vector3_stamped(t, frame, v).data == _ser(vs)
        od = Odometry()
        od.header.stamp, od.header.frame_id, od.child_frame_id = ns_to_stamp(t), frame, 'base_link'
        od.pose.pose = pose.pose
        od.twist.twist.linear, od.twist.twist.angular = np_to_vector3(v), np_to_vector3(w)
        assert cdr.odometry(t, frame, 'base_link', p, qq, v, w).data == _ser(od)
        tf = TransformStamped()
        tf.header, tf.child_frame_id = od.header, f'{frame}_child'
        tf.transform.translation = np_to_vector3(p)
        tf.transform.rotation = pose.pose.orientation
        assert cdr.transform_stamped(t, frame, f'{frame}_child', p, qq).data == _ser(tf)
        assert cdr.string(f'<robot name="{frame}"/>').data == _ser(String(data=f'<robot name="{frame}"/>'))


@pytest.mark.parametrize('names', [('a',), ('flap_LU_RD', 'pitch_LU', 'rudder_hinge', 'stroke'), ()])
def test_joint_state_encoder_matches_rclpy(names):
    from flap_msgs_py.conversions import make_joint_state
    rng = np.random.default_rng(3)
    pos = rng.normal(size=len(names)).tolist()
    vel = rng.normal(size=len(names)).tolist()
    for frame in ('', 'base_link'):
        msg = make_joint_state(123456789012, dict(zip(names, pos)), dict(zip(names, vel)), frame_id=frame)
        assert cdr.joint_state(123456789012, frame, names, pos, vel).data == _ser(msg)
        msg.velocity = []
        assert cdr.joint_state(123456789012, frame, names, pos).data == _ser(msg)


def test_pointcloud_encoder_matches_rclpy():
    from flap_sim.messages import SimOutputs
    from flap_sim.simulator import Simulator
    sim = Simulator(scenario={'name': 'pc', 'duration': 0.01, 'fixed_body': True, 'sensor_noise': False})
    sim.record_strips = True
    sim.run(3)
    out = SimOutputs(sim)
    assert out.elements(3_000_000, raw=True).data == _ser(out.elements(3_000_000))


def test_encode_controller_messages_matches_rclpy():
    """cdr.encode (the embedded runner's bag path for a controller's outputs) writes the bytes of
    rclpy's serialize_message cut by flap_msgs_py.cdr.size.exact_cdr, nonzero covariances included."""
    from builtin_interfaces.msg import Duration
    from geometry_msgs.msg import Transform, Twist, Vector3Stamped
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

    from flap_msgs_py.cdr.size import exact_cdr
    rng = np.random.default_rng(7)

    def v3(m):
        m.x, m.y, m.z = rng.normal(size=3).tolist()
        return m

    msgs = []
    for frame in ('', 'world', 'imu_link', 'body_frd'):
        t = int(rng.integers(0, 10**12))
        vs = Vector3Stamped()
        vs.header.stamp, vs.header.frame_id = ns_to_stamp(t), frame
        v3(vs.vector)
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = ns_to_stamp(t), frame
        imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = rng.normal(size=4).tolist()
        v3(imu.angular_velocity), v3(imu.linear_acceleration)
        imu.angular_velocity_covariance = rng.normal(size=9)
        od = Odometry()
        od.header.stamp, od.header.frame_id, od.child_frame_id = ns_to_stamp(t), frame, frame + 'x'
        v3(od.pose.pose.position), v3(od.twist.twist.linear), v3(od.twist.twist.angular)
        od.pose.covariance = rng.normal(size=36)
        js = JointState()
        js.header.stamp, js.header.frame_id = ns_to_stamp(t), frame
        js.name = ['a', 'rudder', 'wing_bias_left'][:len(frame) % 4]
        js.position = rng.normal(size=len(js.name)).tolist()
        js.effort = rng.normal(size=len(js.name) // 2).tolist()
        tr = MultiDOFJointTrajectory()
        tr.header.stamp, tr.header.frame_id = ns_to_stamp(t), frame
        tr.joint_names = ['base_link', 'x'][:len(frame) % 3]
        for k in range(len(frame) % 3):
            pt = MultiDOFJointTrajectoryPoint()
            tf = Transform()
            v3(tf.translation)
            tf.rotation.w = 0.5
            pt.transforms = [tf] * (k + 1)
            pt.velocities = [Twist(linear=v3(Vector3Stamped().vector))] * k
            pt.accelerations = [Twist(angular=v3(Vector3Stamped().vector))]
            pt.time_from_start = Duration(sec=k, nanosec=12345 * k)
            tr.points.append(pt)
        msgs += [vs, imu, od, js, tr]
    for m in msgs:
        enc = cdr.encode(m)
        assert enc is not None and enc.data == exact_cdr(m, serialize_message(m)), type(m).__name__
        assert enc.data == _ser(m)
    assert cdr.encode(Clock()) is None
