"""ControlStack: the whole control graph in one process, for the embedded runner and replay.

It composes exactly the unit objects the ROS nodes wrap (flap_control.units: FilterUnit, EsoUnit,
ReferenceUnit, TrajectoryUnit, AttitudeUnit) and wires them with an in-process bus that delivers
each published message, depth-first, to every unit subscribed to its topic, like DDS would, but
synchronously and in a fixed order. The runner calls, at each 1 ms physics step and every control
tick (10 ms):

    stack.on_imu(t_ns, imu_msg)    -> [(topic, msg)]   (filtered rates)
    stack.on_pose(t_ns, pose_msg)  -> [(topic, msg)]   (ESO odometry and disturbance)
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
"""
from __future__ import annotations

from collections import defaultdict

from flap_msgs_py import contract as C

from . import messages as M
from .params import load_all
from .robot_params import RobotParams, load_robot_params
from .tasks import make_task
from .units import AttitudeUnit, EsoUnit, FilterUnit, PeriodGate, ReferenceUnit, TrajectoryUnit


class ControlStack:
    """The control graph of config/graphs/closed_loop.yaml without DDS (see module docstring)."""

    def __init__(self, params: dict, task, robot: RobotParams):
        self.params = params
        self.robot = robot
        self.task = task
        self.filter = FilterUnit(params['filter_node'])
        self.eso = EsoUnit(params['eso_node'], robot)
        self.reference = ReferenceUnit(params['reference_node'], task, robot)
        self.units = [self.filter, self.eso, self.reference, self.attitude_unit(params), ]
        self.attitude = self.units[-1]
        self.trajectory = None
        if task.kind == 'position':
            self.trajectory = TrajectoryUnit(params['trajectory_node'], robot, task.d_T)
            self.units.insert(3, self.trajectory)
        self._subs = defaultdict(list)
        for u in self.units:
            C.check_no_sim_only(u.node_name, u.inputs())
            for topic, handler in u.inputs().items():
                if topic == C.POSE.name and u is self.reference:
                    continue                      # the reference ticks on on_tick (its node: on pose)
                self._subs[topic].append(handler)
        self.tick_gate = PeriodGate(params['reference_node']['control_period_s'])
        self.ticks = 0

    @staticmethod
    def attitude_unit(params):
        return AttitudeUnit(params['attitude_node'])

    @classmethod
    def from_config(cls, task: str = 'hover', attitude_controller: str | None = None,
                    trajectory_controller: str | None = None, robot=None, use_rate_filter: bool | None = None,
                    overrides: dict | None = None, control_config=None, tasks_config=None) -> 'ControlStack':
        """Build from config/control.yaml + config/tasks.yaml + the robot's config.

        task: name in tasks.yaml; attitude_controller: tau1|tau2|tau3; trajectory_controller:
        u_t1|u_t2|u_t3 (None: control.yaml's choice); robot: robot name/path or RobotParams;
        use_rate_filter: False feeds raw /flap/imu rates to the attitude controller;
        overrides: {node: {param: value}} on top of control.yaml.
        """
        ov = {k: dict(v) for k, v in (overrides or {}).items()}
        if attitude_controller is not None:
            ov.setdefault('attitude_node', {})['controller'] = attitude_controller
        if trajectory_controller is not None:
            ov.setdefault('trajectory_node', {})['controller'] = trajectory_controller
        if use_rate_filter is not None:
            ov.setdefault('attitude_node', {})['use_rate_filter'] = bool(use_rate_filter)
        ov.setdefault('reference_node', {})['task'] = task
        params = load_all(control_config, ov)
        return cls(params, make_task(task, path=tasks_config), load_robot_params(robot))

    # ---------------------------------------------------------------- bus
    def _publish(self, items, out: list) -> None:
        for topic, msg in items:
            out.append((topic, msg))
            for handler in self._subs.get(topic, ()):
                self._publish(handler(msg), out)

    def _deliver(self, topic: str, msg) -> list:
        out: list = []
        for handler in self._subs.get(topic, ()):
            self._publish(handler(msg), out)
        return self._finish(out) if out else out

    @staticmethod
    def _finish(out: list, t_ns: int | None = None) -> list:
        """Merge the actuator Commands among out into one JointState (last), stamped t_ns or the newest."""
        merged: dict = {}
        rest = []
        stamp = -1
        for topic, msg in out:
            if topic == C.ACTUATOR_COMMAND.name and isinstance(msg, M.Command):
                merged.update(msg.values)
                stamp = max(stamp, msg.t_ns)
            else:
                rest.append((topic, msg))
        if merged:
            rest.append((C.ACTUATOR_COMMAND.name, M.joint_command(stamp if t_ns is None else t_ns, merged)))
        return rest

    # ---------------------------------------------------------------- runner interface
    def on_imu(self, t_ns: int, msg) -> list:
        """IMU sample (sensor_msgs/Imu, body rates rad/s) -> [(topic, msg)]."""
        out = self._released(self.reference.observe_time(int(t_ns)))
        return out + self._deliver(C.IMU.name, msg)

    def on_pose(self, t_ns: int, msg) -> list:
        """Pose sample (geometry_msgs/PoseStamped, world) -> [(topic, msg)]."""
        out = self._released(self.reference.observe_time(int(t_ns)))
        out += self._released(self.reference.observe_pose(msg))
        return out + self._deliver(C.POSE.name, msg)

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
        traj = self.params['trajectory_node']['controller'] if self.trajectory else '-'
        return (f"task={self.task.name} attitude={self.params['attitude_node']['controller']} trajectory={traj} "
                f"rate_filter={self.params['attitude_node']['use_rate_filter']} robot={self.robot.name} "
                f"f_hover={self.robot.f_hover_hz} Hz")
