"""The interface contract of DESIGN.md as code: topic names, QoS profiles, frame ids, joint names.

Every node and tool imports names from here instead of spelling strings. Messages are standard
ROS 2 Jazzy interfaces only, so ros2 bag, Foxglove and PlotJuggler read them with no custom type.

QoS: pose and IMU are sensor data (best effort, keep last); commands and setpoints are reliable;
/robot_description is latched (reliable, transient local, keep last 1: a late subscriber gets it).

Transforms: tf2_msgs is not among the installed interfaces (ros-jazzy-common-interfaces has no
tf2_msgs, and no tf2_msgs wheel is available to the project), so the frame tree goes out as
geometry_msgs/TransformStamped, one message per frame and publication, on /flap/tf (not /tf, whose
type by convention is tf2_msgs/TFMessage). Foxglove's 3D panel reads TransformStamped messages on
any topic as transforms; RViz needs a relay to tf2_msgs/TFMessage on /tf where tf2_msgs exists.
The QoS helpers import rclpy lazily so that this module stays importable without ROS.
"""
from __future__ import annotations

from dataclasses import dataclass

# ---------------------------------------------------------------- frames (REP-103)
FRAME_WORLD = 'world'          # ENU, z up
FRAME_BODY = 'base_link'       # FLU: X ventral, Y left, Z cephalad (up)
FRAME_IMU = 'imu_link'         # coincides with the body frame


# ---------------------------------------------------------------- actuator joint names
JOINT_WING_BIAS_LEFT = 'wing_bias_left'    # rad, positive = dorsal
JOINT_WING_BIAS_RIGHT = 'wing_bias_right'  # rad, positive = dorsal
JOINT_RUDDER = 'rudder'                    # rad
JOINT_FLAP_FREQUENCY = 'flap_frequency'    # Hz
ACTUATOR_JOINTS = (JOINT_WING_BIAS_LEFT, JOINT_WING_BIAS_RIGHT, JOINT_RUDDER, JOINT_FLAP_FREQUENCY)
ACTUATOR_UNITS = {JOINT_WING_BIAS_LEFT: 'rad', JOINT_WING_BIAS_RIGHT: 'rad',
                  JOINT_RUDDER: 'rad', JOINT_FLAP_FREQUENCY: 'Hz'}


@dataclass(frozen=True)
class Topic:
    """A topic of the contract: name, standard message type, QoS class ('sensor' or 'reliable')."""

    name: str
    type: str          # 'pkg/msg/Type'
    qos: str           # 'sensor' | 'reliable' | 'latched' | 'clock'
    doc: str = ''


# ---------------------------------------------------------------- topics
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', 'clock', 'simulation time, published by sim_node')
POSE = Topic('/flap/pose', 'geometry_msgs/msg/PoseStamped', 'sensor', 'body pose in world (mocap-like)')
IMU = Topic('/flap/imu', 'sensor_msgs/msg/Imu', 'sensor', 'gyro rad/s, accel m/s^2, orientation; body frame')
IMU_FILTERED = Topic('/flap/imu/filtered', 'sensor_msgs/msg/Imu', 'sensor', 'low-pass filtered angular rate')
JOINT_STATES = Topic('/flap/joint_states', 'sensor_msgs/msg/JointState', 'sensor', 'stroke, wing pitch, rudder angles')
ODOM = Topic('/flap/odom', 'nav_msgs/msg/Odometry', 'reliable', 'ESO position and velocity estimate')
ESO_DISTURBANCE = Topic('/flap/eso/disturbance', 'geometry_msgs/msg/Vector3Stamped', 'reliable',
                        'ESO lumped disturbance z (N) in world')
SETPOINT_POSITION = Topic('/flap/setpoint/position', 'trajectory_msgs/msg/MultiDOFJointTrajectory', 'reliable',
                          'desired position, velocity, acceleration (world)')
SETPOINT_ATTITUDE = Topic('/flap/setpoint/attitude', 'trajectory_msgs/msg/MultiDOFJointTrajectory', 'reliable',
                          'desired attitude R_d, Omega_d (body), Omega_d_dot')
TORQUE_COMMAND = Topic('/flap/control/torque', 'geometry_msgs/msg/Vector3Stamped', 'reliable',
                       'attitude controller torque tau (body), for analysis')
THRUST_COMMAND = Topic('/flap/control/thrust', 'geometry_msgs/msg/Vector3Stamped', 'reliable',
                       'trajectory controller virtual input u_t (world, m/s^2)')
ACTUATOR_COMMAND = Topic('/flap/actuators/command', 'sensor_msgs/msg/JointState', 'reliable',
                         'actuator commands merged by joint name')
AERO_WRENCH = Topic('/flap/aero/wrench', 'geometry_msgs/msg/WrenchStamped', 'sensor',
                    'total aerodynamic wrench (body); per surface on /flap/aero/wrench/<surface>')
AERO_ELEMENTS = Topic('/flap/aero/elements', 'sensor_msgs/msg/PointCloud2', 'sensor', 'per-strip forces')
AERO_MARKERS = Topic('/flap/aero/markers', 'visualization_msgs/msg/MarkerArray', 'sensor', 'force arrows')
INDUCED_VELOCITY = Topic('/flap/induced_velocity', 'geometry_msgs/msg/Vector3Stamped', 'sensor',
                         'actuator-disk induced velocity (world, m/s)')
SIM_STATUS = Topic('/flap/sim/status', 'diagnostic_msgs/msg/DiagnosticArray', 'reliable', 'simulator status')
GROUND_TRUTH = Topic('/flap/ground_truth/odom', 'nav_msgs/msg/Odometry', 'reliable',
                     'true state, for analysis only: no controller may subscribe')
BRIDGE_STATUS = Topic('/flap/bridge/status', 'diagnostic_msgs/msg/DiagnosticArray', 'reliable', 'bridge status')
BRIDGE_ARM = Topic('/flap/bridge/arm', 'std_msgs/msg/Bool', 'reliable', 'arm (true) / disarm (false)')
ROBOT_DESCRIPTION = Topic('/robot_description', 'std_msgs/msg/String', 'latched',
                          'URDF of the robot (flap_sim.urdf), published once by sim_node')
TF = Topic('/flap/tf', 'geometry_msgs/msg/TransformStamped', 'reliable',
           'frame tree, one message per frame: world->base_link (sim_node: true pose; bridge: mocap) and '
           'each URDF joint (sim_node, from the joint angles)')

ALL_TOPICS = (CLOCK, POSE, IMU, IMU_FILTERED, JOINT_STATES, ODOM, ESO_DISTURBANCE, SETPOINT_POSITION,
              SETPOINT_ATTITUDE, TORQUE_COMMAND, THRUST_COMMAND, ACTUATOR_COMMAND, AERO_WRENCH,
              AERO_ELEMENTS, AERO_MARKERS, INDUCED_VELOCITY, SIM_STATUS, GROUND_TRUTH, BRIDGE_STATUS,
              BRIDGE_ARM, ROBOT_DESCRIPTION, TF)
# health of the control nodes (NaN / stale inputs). Published on change only, so latched: a late
# subscriber (flap preflight, a recorder started later) still gets each node's newest health.
CONTROL_STATUS = Topic('/flap/control/status', 'diagnostic_msgs/msg/DiagnosticArray', 'latched',
                       'control nodes: held outputs on NaN or stale inputs')
ALL_TOPICS = ALL_TOPICS + (CONTROL_STATUS,)
TOPICS_BY_NAME = {t.name: t for t in ALL_TOPICS}

# Written into bags by the recorder and the embedded runner, never published on the graph
# (flap_msgs_py.command_merge says why).
ACTUATOR_COMMAND_MERGED = Topic('/flap/actuators/command_merged', 'sensor_msgs/msg/JointState', 'reliable',
                                'one JointState per control tick: ACTUATOR_JOINTS in that order, then any '
                                'other joint; the per-node /flap/actuators/command merged by name')
BAG_ONLY_TOPICS = (ACTUATOR_COMMAND_MERGED,)

# Topics only the simulator produces; flap_control must never subscribe to them.
SIM_ONLY_TOPICS = (GROUND_TRUTH.name, AERO_WRENCH.name, AERO_ELEMENTS.name, AERO_MARKERS.name,
                   INDUCED_VELOCITY.name, SIM_STATUS.name, JOINT_STATES.name)


def check_no_sim_only(who: str, topics) -> None:
    """Raise RuntimeError naming `who` when its subscriptions `topics` hold a sim-only topic."""
    bad = sorted(set(topics) & set(SIM_ONLY_TOPICS))
    if bad:
        raise RuntimeError(f'{who} subscribes to sim-only topics {bad}')


def aero_wrench_topic(surface: str) -> str:
    """Per-surface wrench topic name, e.g. /flap/aero/wrench/wing_LU."""
    return f'{AERO_WRENCH.name}/{surface}'


# ---------------------------------------------------------------- QoS
SENSOR_QOS_DEPTH = 10
RELIABLE_QOS_DEPTH = 10
LATCHED_QOS_DEPTH = 1


def qos_profile(kind: str):
    """rclpy QoSProfile for a contract QoS class ('sensor', 'reliable', 'latched', 'clock')."""
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
    if kind == 'sensor':
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SENSOR_QOS_DEPTH,
                          reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
    if kind == 'reliable':
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RELIABLE_QOS_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    if kind == 'latched':
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=LATCHED_QOS_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if kind == 'clock':
        # Same as rclpy's clock subscription default: reliable, keep last 1... but the time source
        # subscribes with depth 1 best effort in Jazzy; a reliable publisher serves both.
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f'unknown QoS class {kind!r}: expected sensor, reliable, latched or clock')


def topic_qos(topic: Topic):
    """rclpy QoSProfile of a contract topic."""
    return qos_profile(topic.qos)


# ---------------------------------------------------------------- studies
# Only in the MCAPs `flap study` writes (not on the live graph, so not in ALL_TOPICS): one
# DiagnosticStatus per study case, its key/values the case's CSV row (flap_sim.studies.output).
STUDY_CASES = Topic('/flap/study/cases', 'diagnostic_msgs/msg/DiagnosticArray', 'reliable',
                    'aerodynamic study cases (flap study MCAPs only)')
