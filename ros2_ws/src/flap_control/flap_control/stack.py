"""ControlStack: the whole control graph in one process, for the embedded runner and replay.

It composes exactly the unit objects the ROS nodes wrap (flap_control.units: FilterUnit, EsoUnit,
ReferenceUnit, TrajectoryUnit, AttitudeUnit) and wires them with an in-process bus that delivers
each published record, depth-first, to every unit subscribed to its topic, like DDS would, but
synchronously and in a fixed order. The stack is the edge: messages in (each decoded once into its
record, flap_control.messages.from_msg, which rejects a message that is no measurement: non-finite
or beyond config/control.yaml's input_limits; the units subscribed to it then drop it, count it and
report it), messages out (to_msg; a record holding a non-finite value is neither delivered nor
published, like the nodes' last guard). The runner calls, at each 1 ms physics step and every control
tick (10 ms):

    stack.on_imu(t_ns, imu_msg)    -> [(topic, msg)]   (filtered rates)
    stack.on_pose(t_ns, pose_msg)  -> [(topic, msg)]   (ESO odometry and disturbance)
    stack.on_imu_sample(t_ns, stamp_ns, gyro, accel, q_xyzw), stack.on_pose_sample(t_ns, stamp_ns, p, q_xyzw):
                                   the same from the simulator's samples (the embedded runner's path)
    stack.on_tick(t_ns)            -> [(topic, msg)]   (the first call at or after each control
                                                       period boundary: setpoints, thrust, torque, and
                                                       ONE /flap/actuators/command JointState holding
                                                       wing_bias_left, wing_bias_right, rudder and
                                                       flap_frequency, stamped t_ns)

and publishes (writes to the bag) what comes back and applies the actuator command to the sim.
Messages are standard ROS 2 messages (rclpy message classes; no rclpy node, no DDS). The tick runs
after the step's sensor messages, like the reference node, which ticks on the first sensor message
stamped at or after each boundary (the IMU sample at t; the mocap pose arrives later, its latency).

    stack = ControlStack.from_config(task='v_circle', attitude_controller='tau3',
                                     trajectory_controller='u_t1', robot='xwing')

A user attitude controller (flap_control.plugin.Controller) replaces the built-in law by dotted name:
ControlStack.from_config(task='hover', attitude_plugin='flap_control.examples.pd_attitude:PdAttitude',
overrides={'attitude_node': {'plugin_params': {...}}}) (docs/plugin_controllers.md).
"""
from __future__ import annotations

from collections import defaultdict

from flap_msgs_py import contract as C

from . import messages as M
from .limits import InputLimits, first_non_finite, load_input_limits
from .params import build_params, load_all
from .records import ZERO_COV, ActuatorCommand, ImuSample, PoseSample
from .robot_params import RobotParams, load_robot_params
from .tasks import make_task
from .units import AttitudeUnit, EsoUnit, FilterUnit, PeriodGate, ReferenceUnit, TrajectoryUnit


class ControlStack:
    """The control graph of config/graphs/closed_loop.yaml without DDS (see module docstring)."""

    def __init__(self, params: dict, task, robot: RobotParams, limits: InputLimits | None = None):
        self.params = params
        self.limits = limits if limits is not None else load_input_limits()
        self.dropped_outputs = 0         # records a unit produced with a non-finite value (not published)
        self.robot = robot
        self.task = task
        typed = {node: build_params(node, p) for node, p in params.items()}
        self.filter = FilterUnit(typed['filter_node'])
        self.eso = EsoUnit(typed['eso_node'], robot)
        self.reference = ReferenceUnit(typed['reference_node'], task, robot)
        self.attitude = AttitudeUnit(typed['attitude_node'], robot=robot)
        self.units = [self.filter, self.eso, self.reference, self.attitude]
        self.trajectory = None
        if task.kind == 'position':
            self.trajectory = TrajectoryUnit(typed['trajectory_node'], robot, task.d_T)
            self.units.insert(3, self.trajectory)
        self._subs = defaultdict(list)
        for u in self.units:
            C.check_no_sim_only(u.node_name, u.inputs())
            for topic, handler in u.inputs().items():
                if topic == C.POSE.name and u is self.reference:
                    continue                      # the reference ticks on on_tick (its node: on pose)
                self._subs[topic].append((u, handler))
        self.tick_gate = PeriodGate(typed['reference_node'].control_period_s)
        self.ticks = 0

    @classmethod
    def from_config(cls, task: str = 'hover', attitude_controller: str | None = None,
                    trajectory_controller: str | None = None, robot=None, use_rate_filter: bool | None = None,
                    overrides: dict | None = None, control_config=None, tasks_config=None,
                    attitude_plugin: str | None = None) -> 'ControlStack':
        """Build from config/control.yaml + config/tasks.yaml + the robot's config.

        task: name in tasks.yaml; attitude_controller: tau1|tau2|tau3; trajectory_controller:
        u_t1|u_t2|u_t3 (None: control.yaml's choice); robot: robot name/path or RobotParams;
        use_rate_filter: False feeds raw /flap/imu rates to the attitude controller;
        overrides: {node: {param: value}} on top of control.yaml; attitude_plugin: dotted name of a
        user attitude controller (flap_control.plugin), its arguments in attitude_node.plugin_params.
        """
        ov = {k: dict(v) for k, v in (overrides or {}).items()}
        if attitude_controller is not None:
            ov.setdefault('attitude_node', {})['controller'] = attitude_controller
        if attitude_plugin is not None:
            ov.setdefault('attitude_node', {})['plugin'] = attitude_plugin
        if trajectory_controller is not None:
            ov.setdefault('trajectory_node', {})['controller'] = trajectory_controller
        if use_rate_filter is not None:
            ov.setdefault('attitude_node', {})['use_rate_filter'] = bool(use_rate_filter)
        ov.setdefault('reference_node', {})['task'] = task
        params = load_all(control_config, ov)
        return cls(params, make_task(task, path=tasks_config), load_robot_params(robot),
                   load_input_limits(control_config))

    # ---------------------------------------------------------------- bus (records)
    def _publish(self, items, out: list) -> None:
        for topic, rec in items:
            if first_non_finite(rec) is not None:
                self.dropped_outputs += 1
                continue
            out.append((topic, rec))
            for _unit, handler in self._subs.get(topic, ()):
                self._publish(handler(rec), out)

    def _deliver(self, topic: str, rec) -> list:
        out: list = []
        for _unit, handler in self._subs.get(topic, ()):
            self._publish(handler(rec), out)
        return self._finish(out) if out else out

    @staticmethod
    def _finish(out: list, t_ns: int | None = None) -> list:
        """The records of out as messages, the actuator commands merged into one JointState (last),
        stamped t_ns or the newest."""
        merged: dict = {}
        rest = []
        stamp = -1
        for topic, rec in out:
            if type(rec) is ActuatorCommand:
                merged.update(rec.values)
                stamp = max(stamp, rec.t_ns)
            else:
                rest.append((topic, M.to_msg(rec)))
        if merged:
            rest.append((C.ACTUATOR_COMMAND.name, M.joint_command(stamp if t_ns is None else t_ns, merged)))
        return rest

    # ---------------------------------------------------------------- runner interface (messages)
    def on_imu(self, t_ns: int, msg) -> list:
        """IMU sample (sensor_msgs/Imu, body rates rad/s) -> [(topic, msg)]."""
        out = self._released(self.reference.observe_time(int(t_ns)))
        return out + self.deliver(C.IMU.name, msg)

    def on_pose(self, t_ns: int, msg) -> list:
        """Pose sample (geometry_msgs/PoseStamped, world) -> [(topic, msg)]."""
        out = self._released(self.reference.observe_time(int(t_ns)))
        try:
            rec = M.from_msg(C.POSE.name, msg, self.limits)
        except ValueError as exc:
            return out + self._rejected(C.POSE.name, M.stamp_ns(msg.header), str(exc), (self.reference,))
        out += self._released(self.reference.observe_pose(rec))
        return out + self._deliver(C.POSE.name, rec)

    def on_imu_sample(self, t_ns: int, stamp_ns: int, gyro, accel, q_xyzw) -> list:
        """on_imu from the simulator's sample itself (body rates rad/s, specific force m/s^2, the
        orientation x, y, z, w), without an rclpy message: the record on_imu would decode from the
        Imu message the simulator builds of it (the embedded runner's path)."""
        rec = ImuSample(int(stamp_ns), C.FRAME_IMU, tuple(float(x) for x in q_xyzw), tuple(float(x) for x in gyro),
                        tuple(float(x) for x in accel), ZERO_COV, ZERO_COV, ZERO_COV)
        out = self._released(self.reference.observe_time(int(t_ns)))
        why = self.limits.check(C.IMU.name, rec)
        if why is not None:
            return out + self._rejected(C.IMU.name, rec.t_ns, why)
        return out + self._deliver(C.IMU.name, rec)

    def on_pose_sample(self, t_ns: int, stamp_ns: int, position, q_xyzw) -> list:
        """on_pose from the simulator's sample itself (position m world, orientation x, y, z, w)."""
        rec = PoseSample(int(stamp_ns), C.FRAME_WORLD, tuple(float(x) for x in position),
                         tuple(float(x) for x in q_xyzw))
        out = self._released(self.reference.observe_time(int(t_ns)))
        why = self.limits.check(C.POSE.name, rec)
        if why is not None:
            return out + self._rejected(C.POSE.name, rec.t_ns, why, (self.reference,))
        out += self._released(self.reference.observe_pose(rec))
        return out + self._deliver(C.POSE.name, rec)

    def on_time(self, t_ns: int) -> list:
        """A time mark without a sample (/clock under sim time) -> [(topic, msg)]: releases a tick
        held past its due pose (ReferenceUnit.observe_time); call on_tick(t_ns) after it."""
        return self._released(self.reference.observe_time(int(t_ns)))

    def release(self, items: list) -> list:
        """Records the reference produced outside the calls above (a held tick released on wall time,
        units.ReferenceTrigger.on_wall) -> [(topic, msg)], published through the graph."""
        return self._released(items)

    def deliver(self, topic: str, msg) -> list:
        """Any other input message (e.g. a logged /flap/setpoint/attitude in replay) -> [(topic, msg)]:
        decoded and handed to the units subscribed to topic."""
        try:
            rec = M.from_msg(topic, msg, self.limits)
        except ValueError as exc:
            return self._rejected(topic, M.stamp_ns(msg.header), str(exc))
        return self._deliver(topic, rec)

    def _rejected(self, topic: str, t: int, why: str, also=()) -> list:
        """A sample stamped t that from_msg (or limits.check) rejected: every unit subscribed to
        topic (and those in also) drops it."""
        out: list = []
        for unit in (*also, *(u for u, _h in self._subs.get(topic, ()))):
            self._publish(unit.on_bad_input(topic, t, why), out)
        return self._finish(out)

    def _released(self, items: list) -> list:
        """A held tick the reference released (see ReferenceUnit): publish it through the graph."""
        if not items:
            return []
        out: list = []
        self._publish(items, out)
        return self._finish(out)

    def on_tick(self, t_ns: int) -> list:
        """Control tick: the first call at or after each period boundary computes (calling it every
        step or once per period is the same) -> setpoints, thrust, torque, one merged actuator command."""
        if not self.tick_gate.due(int(t_ns)):
            return []
        return self._tick(int(t_ns))

    def _tick(self, t_ns: int) -> list:
        self.ticks += 1
        out: list = []
        self._publish(self.reference.tick(t_ns), out)
        return self._finish(out, t_ns)

    # ---------------------------------------------------------------- introspection
    @property
    def health_events(self) -> dict:
        """{node: number of health changes} (NaN or stale inputs held)."""
        return {u.node_name: u.health.events for u in self.units}

    def describe(self) -> str:
        a = self.params['attitude_node']
        traj = self.params['trajectory_node']['controller'] if self.trajectory else '-'
        law = a['plugin'] or a['controller']
        gains = self.params['attitude_node']['gain_set']
        if self.trajectory:
            gains += '/' + self.params['trajectory_node']['gain_set']
        return (f"task={self.task.name} attitude={law} trajectory={traj} gain_sets={gains} "
                f"rate_filter={a['use_rate_filter']} robot={self.robot.name} "
                f"f_hover={self.robot.f_hover_hz} Hz")
