"""ROS messages of every simulator topic, built in one place for sim_node and the embedded runner.

`SimOutputs(sim)` decides what is due after each step and builds it: sensor samples whose latency
has passed (/flap/pose, /flap/imu), and at their configured rates (config/sim.yaml `publish`)
/clock, /flap/joint_states, /flap/aero/wrench (total, body frame, about the root's com) plus one per
surface (/flap/aero/wrench/<surface>, surface body frame, about the surface origin),
/flap/aero/elements (PointCloud2, one point per strip), /flap/aero/markers (arrows),
/flap/induced_velocity, /flap/ground_truth/odom, /flap/sim/status and /flap/tf (one TransformStamped
per frame of flap_sim.urdf.FrameTree: world->base_link from the true pose, each joint's child frame
from the joint angles), and once, at the first call, /robot_description (the URDF of flap_sim.urdf).
Nothing is built on steps where nothing is due. Frames: world ENU, body FLU (contract FRAME_WORLD /
FRAME_BODY).

PointCloud2 fields (float32, world frame, per strip): x y z (leading-edge point, m), surface (index),
alpha (rad), alpha_dot (rad/s), u_w x/y/z (m/s), lift_x/y/z, drag_x/y/z, rot_x/y/z, am_x/y/z (N),
cop_x/y/z (translational centre of pressure, m).
"""
from __future__ import annotations

import mujoco
import numpy as np

from flap_msgs_py import contract
from flap_msgs_py.conversions import make_pose_stamped, ns_to_stamp, np_to_vector3

from flap_msgs_py.cdr import encoders as cdr
from .kinematics import wrench_totals

ELEMENT_FIELDS = ('x', 'y', 'z', 'surface', 'alpha', 'alpha_dot', 'u_w_x', 'u_w_y', 'u_w_z',
                  'lift_x', 'lift_y', 'lift_z', 'drag_x', 'drag_y', 'drag_z', 'rot_x', 'rot_y', 'rot_z',
                  'am_x', 'am_y', 'am_z', 'cop_x', 'cop_y', 'cop_z')
STRIP_TOPICS = ('aero_elements', 'aero_markers')


def _period(rate_hz: float, dt_s: float) -> int:
    return 0 if rate_hz <= 0 else max(1, int(round(1.0 / (rate_hz * dt_s))))


class SimOutputs:
    """Messages due after each step of `sim` (a Simulator). Call `due()` once per step."""

    def __init__(self, sim):
        from builtin_interfaces.msg import Time  # noqa: F401  (fail early without ROS messages)
        self.sim = sim
        rates = sim.settings['publish']
        self.periods = {k: _period(v, sim.dt_s) for k, v in rates.items()}
        self.marker_scale = sim.settings['marker_scale']
        self.per_strip_markers = sim.settings['marker_per_strip']
        self._markers = None
        self._js_names = None
        self._status_level = 0
        self._wrench_topics = [contract.aero_wrench_topic(n) for n in sim.surface_names]
        self._surface_frames = [s.body for s in sim.robot.surfaces]
        self._wrench_buf = None
        self.sensor_objects: list = []
        self._description_due = True
        self._frames = None

    def strips_due_next(self) -> bool:
        """True when the coming step must produce per-strip aero outputs."""
        k = self.sim.step_count + 1
        return any(self.periods[t] and k % self.periods[t] == 0 for t in STRIP_TOPICS)

    def prepare(self) -> None:
        """Call before sim.step(): asks for per-strip outputs when they will be published."""
        self.sim.want_strips(self.strips_due_next())

    def due(self, raw: bool = False, objects: bool = False) -> list:
        """[(topic, t_ns, msg)] due now (after a step), sensor samples first. raw=True gives the
        fixed-layout messages (pose, IMU, clock, wrenches, induced velocity, ground truth) as
        cdr.Serialized bytes instead of rclpy messages (the embedded runner's fast bag path).
        objects=True (with raw): the pose and IMU samples are also built as rclpy messages, in
        `self.sensor_objects` [(topic, msg)] in the same order (for a controller in the process, while
        the bag gets the bytes); objects='samples': `self.sensor_objects` holds the samples themselves,
        (topic, (stamp_ns, position, q_xyzw)) for the pose and (topic, (stamp_ns, gyro, accel, q_xyzw))
        for the IMU (numpy arrays; no message is built)."""
        sim = self.sim
        k = sim.step_count
        t = sim.time_ns
        out = []
        samples = objects == 'samples'
        if objects:
            objs = self.sensor_objects = []
        for sample in sim.mocap.pop_ready(k):
            stamp, p, q = sample
            out.append((contract.POSE.name, t, cdr.pose_stamped(stamp, contract.FRAME_WORLD, p, q) if raw
                        else self.pose(stamp, p, q)))
            if objects:
                objs.append((contract.POSE.name, sample if samples else self.pose(stamp, p, q)))
        for sample in sim.imu.pop_ready(k):
            stamp, gyro, acc, q = sample
            out.append((contract.IMU.name, t, cdr.imu(stamp, contract.FRAME_IMU, q, gyro, acc) if raw
                        else self.imu(stamp, gyro, acc, q)))
            if objects:
                objs.append((contract.IMU.name, sample if samples else self.imu(stamp, gyro, acc, q)))
        P = self.periods
        aero_t = max(0, t - sim.dt_ns)   # aerodynamics describe the state at the start of the step
        if P['clock'] and k % P['clock'] == 0:
            out.append((contract.CLOCK.name, t, cdr.clock(t) if raw else self.clock(t)))
        if P['joint_states'] and k % P['joint_states'] == 0:
            out.append((contract.JOINT_STATES.name, t, self.joint_states(t, raw)))
        if sim.aero is not None:
            if P['aero_wrench'] and k % P['aero_wrench'] == 0:
                out.extend((topic, t, msg) for topic, msg in self.wrenches(aero_t, raw))
            if P['aero_elements'] and k % P['aero_elements'] == 0 and sim.aero.alpha is not None:
                out.append((contract.AERO_ELEMENTS.name, t, self.elements(aero_t, raw)))
            if P['aero_markers'] and k % P['aero_markers'] == 0 and sim.aero.alpha is not None:
                out.append((contract.AERO_MARKERS.name, t, self.markers(aero_t)))
        if P['induced_velocity'] and k % P['induced_velocity'] == 0:
            out.append((contract.INDUCED_VELOCITY.name, t,
                        cdr.vector3_stamped(aero_t, contract.FRAME_WORLD, sim.induced_velocity) if raw
                        else self.vector(aero_t, sim.induced_velocity, contract.FRAME_WORLD)))
        if P['ground_truth'] and k % P['ground_truth'] == 0:
            out.append((contract.GROUND_TRUTH.name, t, self.ground_truth(raw)))
        if (P['status'] and k % P['status'] == 0) or sim.done:
            out.append((contract.SIM_STATUS.name, t, self.status()))
        if P['tf'] and k % P['tf'] == 0:
            out.extend((contract.TF.name, t, msg) for msg in self.transforms(t, raw))
        if self._description_due:
            self._description_due = False
            out.append((contract.ROBOT_DESCRIPTION.name, t, self.robot_description(raw)))
        return out

    # ------------------------------------------------------------ builders
    @staticmethod
    def clock(t_ns: int):
        from rosgraph_msgs.msg import Clock
        return Clock(clock=ns_to_stamp(t_ns))

    @staticmethod
    def pose(stamp_ns: int, p, q_xyzw):
        from geometry_msgs.msg import PoseStamped
        msg = PoseStamped()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.header.frame_id = contract.FRAME_WORLD
        pp, o = msg.pose.position, msg.pose.orientation
        pp.x, pp.y, pp.z = float(p[0]), float(p[1]), float(p[2])
        o.x, o.y, o.z, o.w = float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]), float(q_xyzw[3])
        return msg

    @staticmethod
    def imu(stamp_ns: int, gyro, acc, q_xyzw):
        from sensor_msgs.msg import Imu
        msg = Imu()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.header.frame_id = contract.FRAME_IMU
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        o.x, o.y, o.z, o.w = float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]), float(q_xyzw[3])
        w.x, w.y, w.z = float(gyro[0]), float(gyro[1]), float(gyro[2])
        a.x, a.y, a.z = float(acc[0]), float(acc[1]), float(acc[2])
        return msg

    def joint_states(self, t_ns: int, raw: bool = False):
        """Every joint of the robot (rad, rad/s) plus each crank's stroke phi as '<crank>' (rad)."""
        from sensor_msgs.msg import JointState
        names, q, v = self.sim.joint_positions()
        if raw:
            if self._js_names is None:
                self._js_names = tuple(names) + tuple(c.name for c in self.sim.robot.cranks)
            cr = self.sim.drives.cranks
            return cdr.joint_state(t_ns, '', self._js_names, q.tolist() + cr.phi.tolist(),
                                   v.tolist() + cr.phi_dot.tolist())
        msg = JointState()
        msg.header.stamp = ns_to_stamp(t_ns)
        cr = self.sim.drives.cranks
        msg.name = list(names) + [c.name for c in self.sim.robot.cranks]
        msg.position = [float(x) for x in q] + cr.phi.tolist()
        msg.velocity = [float(x) for x in v] + cr.phi_dot.tolist()
        return msg

    def wrenches(self, t_ns: int, raw: bool = False) -> list:
        """Total wrench (body frame, about the root com) and one per surface (its body frame, about
        the surface origin)."""
        from geometry_msgs.msg import WrenchStamped
        sim = self.sim
        if raw:
            return self._wrenches_raw(t_ns)
        res = sim.aero
        d = sim.data
        out = []
        F = res.force_total[0]
        root = sim.root.body
        R_root = d.xmat[root].reshape(3, 3)
        com = d.xipos[root]
        origin = sim.kinematics.origin[0]
        Ftot = F.sum(axis=0)
        Mtot = (res.moment_origin[0] + np.cross(origin - com, F)).sum(axis=0)
        msg = WrenchStamped()
        msg.header.stamp = ns_to_stamp(t_ns)
        msg.header.frame_id = contract.FRAME_BODY
        msg.wrench.force = np_to_vector3(R_root.T @ Ftot)
        msg.wrench.torque = np_to_vector3(R_root.T @ Mtot)
        out.append((contract.AERO_WRENCH.name, msg))
        for s, name in enumerate(sim.surface_names):
            Rb = sim.kinematics.R[0, s]
            w = WrenchStamped()
            w.header.stamp = msg.header.stamp
            w.header.frame_id = sim.robot.surfaces[s].body
            w.wrench.force = np_to_vector3(Rb.T @ F[s])
            w.wrench.torque = np_to_vector3(Rb.T @ res.moment_origin[0, s])
            out.append((contract.aero_wrench_topic(name), w))
        return out

    def _wrenches_raw(self, t_ns: int) -> list:
        sim = self.sim
        res, d = sim.aero, sim.data
        F = res.force_total[0]
        M0 = res.moment_origin[0]
        root = sim.root.body
        R_root = d.xmat[root].reshape(3, 3)
        origin = sim.kinematics.origin[0]
        Rs = sim.kinematics.R[0]
        S = F.shape[0]
        if self._wrench_buf is None or self._wrench_buf[0].shape[0] != S:
            self._wrench_buf = (np.empty((S, 3)), np.empty((S, 3)), np.empty(6))
        Fb, Mb, tot = self._wrench_buf
        # sum of F, sum of M0 + (origin - com) x F; each surface's force and moment in its body frame
        # (compiled, numpy's operations in numpy's order: the same bytes)
        wrench_totals(F, M0, origin, d.xipos[root], Rs, Fb, Mb, tot)
        Ftot, Mtot = tot[:3], tot[3:]
        out = [(contract.AERO_WRENCH.name, cdr.wrench_stamped(t_ns, contract.FRAME_BODY, R_root.T @ Ftot, R_root.T @ Mtot))]
        for s in range(len(self._wrench_topics)):
            out.append((self._wrench_topics[s], cdr.wrench_stamped(t_ns, self._surface_frames[s], Fb[s], Mb[s])))
        return out

    def elements(self, t_ns: int, raw: bool = False):
        from sensor_msgs.msg import PointCloud2, PointField
        res = self.sim.aero
        M = res.alpha.shape[-1]
        surf = np.empty(M)
        for s, sl in enumerate(self.sim.aero_system.slices):
            surf[sl] = s
        cols = [res.point[0], surf[:, None], res.alpha[0][:, None], res.alpha_dot[0][:, None], res.u_w[0],
                res.lift[0], res.drag[0], res.rotational[0], res.added_mass[0], res.cop_translational[0]]
        data = np.ascontiguousarray(np.hstack(cols).astype(np.float32))
        if raw:
            return cdr.pointcloud2_float32(t_ns, contract.FRAME_WORLD, ELEMENT_FIELDS, data)
        msg = PointCloud2()
        msg.header.stamp = ns_to_stamp(t_ns)
        msg.header.frame_id = contract.FRAME_WORLD
        msg.height, msg.width = 1, M
        msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                      for i, n in enumerate(ELEMENT_FIELDS)]
        msg.is_bigendian = False
        msg.point_step = 4 * len(ELEMENT_FIELDS)
        msg.row_step = msg.point_step * M
        msg.data = data.tobytes()
        msg.is_dense = True
        return msg

    def markers(self, t_ns: int):
        """Force arrows (world): with marker_per_strip false (default), one ARROW per surface from its
        force-weighted translational centre of pressure along its total force; with true, one
        LINE_LIST per surface with a segment per strip (slower: a Point object per end). The same
        MarkerArray object is updated and returned each time (publish or write it before the next call)."""
        from geometry_msgs.msg import Point
        from visualization_msgs.msg import Marker, MarkerArray
        res = self.sim.aero
        stamp = ns_to_stamp(t_ns)
        scale = self.marker_scale
        cop = res.cop_translational[0]
        force = res.force[0]
        if self._markers is None:       # built once (a Marker costs ~0.2 ms to construct), then updated
            self._markers = MarkerArray()
            for s, name in enumerate(self.sim.surface_names):
                mk = Marker()
                mk.header.frame_id = contract.FRAME_WORLD
                mk.ns = name
                mk.id = s
                mk.action = Marker.ADD
                mk.pose.orientation.w = 1.0
                mk.color.r, mk.color.g, mk.color.b, mk.color.a = 0.9, 0.2, 0.2, 1.0
                self._markers.markers.append(mk)
        arr = self._markers
        for s, (mk, sl) in enumerate(zip(arr.markers, self.sim.aero_system.slices)):
            mk.header.stamp = stamp
            f = force[sl]
            if self.per_strip_markers:
                mk.type = Marker.LINE_LIST
                mk.scale.x = 0.001
                a, b = cop[sl], cop[sl] + scale * f
                pts = []
                for p0, p1 in zip(a.tolist(), b.tolist()):
                    pts.append(Point(x=p0[0], y=p0[1], z=p0[2]))
                    pts.append(Point(x=p1[0], y=p1[1], z=p1[2]))
                mk.points = pts
            else:
                mk.type = Marker.ARROW
                mk.scale.x, mk.scale.y, mk.scale.z = 0.002, 0.004, 0.006
                mag = np.linalg.norm(f, axis=1)
                w = mag / mag.sum() if mag.sum() > 0 else np.full(len(mag), 1.0 / len(mag))
                p0 = w @ cop[sl]
                p1 = p0 + scale * f.sum(axis=0)
                if len(mk.points) != 2:
                    mk.points = [Point(), Point()]
                a, b = mk.points
                a.x, a.y, a.z = p0.tolist()
                b.x, b.y, b.z = p1.tolist()
        return arr

    @staticmethod
    def vector(t_ns: int, v, frame: str):
        from geometry_msgs.msg import Vector3Stamped
        msg = Vector3Stamped()
        msg.header.stamp = ns_to_stamp(t_ns)
        msg.header.frame_id = frame
        msg.vector = np_to_vector3(v)
        return msg

    def ground_truth(self, raw: bool = False):
        """nav_msgs/Odometry: pose in world; twist in the body frame (child_frame_id), as the standard says."""
        if raw:
            sim = self.sim
            d, qa, va = sim.data, sim.root.qadr, sim.root.vadr
            q = d.qpos[qa + 3:qa + 7]
            sgn = 1.0 if q[0] >= 0 else -1.0
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, q)
            return cdr.odometry(sim.time_ns, contract.FRAME_WORLD, contract.FRAME_BODY, d.qpos[qa:qa + 3],
                                (sgn * q[1], sgn * q[2], sgn * q[3], sgn * q[0]),
                                R.reshape(3, 3).T @ d.qvel[va:va + 3], d.qvel[va + 3:va + 6])
        from nav_msgs.msg import Odometry
        st = self.sim.true_state()
        msg = Odometry()
        msg.header.stamp = ns_to_stamp(st.t_ns)
        msg.header.frame_id = contract.FRAME_WORLD
        msg.child_frame_id = contract.FRAME_BODY
        msg.pose.pose = make_pose_stamped(st.t_ns, contract.FRAME_WORLD, st.position_m, st.R).pose
        msg.twist.twist.linear = np_to_vector3(st.R.T @ st.velocity_m_s)
        msg.twist.twist.angular = np_to_vector3(st.omega_body_rad_s)
        return msg

    def robot_description(self, raw: bool = False):
        """std_msgs/String: the robot's URDF (flap_sim.urdf.robot_urdf of the simulator's model)."""
        from .urdf import robot_urdf
        text = robot_urdf(self.sim.robot, self.sim.model)
        if raw:
            return cdr.string(text)
        from std_msgs.msg import String
        return String(data=text)

    def transforms(self, t_ns: int, raw: bool = False) -> list:
        """geometry_msgs/TransformStamped per frame, stamped t_ns (the state after the step, as ground truth)."""
        if self._frames is None:
            from .urdf import FrameTree
            self._frames = FrameTree(self.sim.model, self.sim.robot)
        tfs = self._frames.transforms(self.sim.data.qpos)
        if raw:
            return [cdr.transform_stamped(t_ns, parent, child, p, q) for parent, child, p, q in tfs]
        from geometry_msgs.msg import TransformStamped
        out = []
        for parent, child, p, q in tfs:
            m = TransformStamped()
            m.header.stamp = ns_to_stamp(t_ns)
            m.header.frame_id, m.child_frame_id = parent, child
            tr, r = m.transform.translation, m.transform.rotation
            tr.x, tr.y, tr.z = (float(v) for v in p)
            r.x, r.y, r.z, r.w = (float(v) for v in q)
            out.append(m)
        return out

    def status(self):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        sim = self.sim
        arr = DiagnosticArray()
        arr.header.stamp = ns_to_stamp(sim.time_ns)
        st = DiagnosticStatus()
        st.name = 'flap_sim'
        st.hardware_id = sim.robot.name
        if sim.done:
            st.level = DiagnosticStatus.OK if sim.success else DiagnosticStatus.ERROR
            st.message = f'ended: {sim.end_reason}: {sim.end_detail}'
        else:
            st.level = DiagnosticStatus.OK
            st.message = 'running'
        vals = {'scenario': sim.scenario.name, 'time_s': f'{sim.time_s:.3f}', 'seed': str(sim.seed),
                'end_reason': sim.end_reason.value if sim.end_reason else '', 'flap_frequency_hz': f'{sim.crank_frequency_hz:.3f}',
                'wake_delay_s': f'{sim.wake_delay_s:.4f}'}
        vals.update({f'command.{k}': f'{v:.6g}' for k, v in sim.commands.items()})
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr.status = [st]
        return arr
