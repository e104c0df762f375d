"""bridge_node: the real robot's stand-in for sim_node (thin rclpy wrapper around BridgeCore).

    ros2 run flap_bridge bridge_node --ros-args -p port:=/dev/ttyUSB0 -p mocap_source:=qualisys

In:  /flap/actuators/command (sensor_msgs/JointState, merged by joint name);
     mocap: geometry_msgs/PoseStamped on `mocap_topic` (sensor-data QoS, vrpn_mocap / Qualisys
     driver style) or the direct Qualisys RT client (mocap_source: qualisys);
     arm / disarm: topic /flap/bridge/arm (std_msgs/Bool) or service /flap/bridge/arm (std_srvs/SetBool).
Out: /flap/pose (PoseStamped, world), /flap/imu (sensor_msgs/Imu: orientation, body angular velocity
     from successive mocap rotations; linear_acceleration_covariance[0] = -1: not measured),
     /flap/tf (geometry_msgs/TransformStamped world->base_link, the same mocap pose, for Foxglove's 3D
     panel with the URDF of /robot_description),
     /flap/bridge/status (diagnostic_msgs/DiagnosticArray: state, measured mocap / command / TX rates,
     last error), and the RC frames on the serial port (TX thread at tx_rate_hz).
Parameters (empty / 0 = take config/bridge.yaml's value): config, port, protocol, mocap_source,
mocap_topic, tx_rate_hz, qualisys_host, qualisys_port, qualisys_body, command_timeout_s,
pose_timeout_s; arm_on_ready (default false; only for
hardware-in-the-loop simulation: arms once, after commands and a pose inside the geofence have been
fresh for arm_ready_hold_s (safety clock), and never while ROS time has not started). "Fresh" for
this auto-arm is tighter than the failsafe timeouts: the newest command must have arrived, and be
stamped, at most arm_ready_max_age_s ago (and the newest pose have arrived as recently), all through
the hold, i.e. the controllers' command stream is live, not merely within command_timeout_s.
Under use_sim_time the node never arms on a real serial port, nor before /clock has started (see
flap_bridge.core). The node starts disarmed; on shutdown it sends failsafe frames for a few periods before closing.
Timing (the module drops the link after 70 ms without a frame): the callbacks run on ONE executor
thread, the frames on the TX thread (serial_tx); startup objects are frozen out of the GC; the whole
process runs at SCHED_FIFO `serial.realtime_priority` when that is permitted (status: tx_realtime).
"""
from __future__ import annotations

import gc
import signal
import sys
import threading
import time

from flap_msgs_py.env import ensure_local_dds

GIL_SWITCH_INTERVAL_S = 0.001
PARAMETERS = {
    'config': 'bridge.yaml',
    'port': '',
    'protocol': '',
    'mocap_source': '',
    'mocap_topic': '',
    'tx_rate_hz': 0.0,
    'qualisys_host': '',
    'qualisys_port': 0,
    'qualisys_body': '',
    'command_timeout_s': 0.0,
    'pose_timeout_s': 0.0,
    'arm_on_ready': False,
    'arm_ready_hold_s': 0.2,
    'arm_ready_max_age_s': 0.05,
}


def _overrides(p: dict) -> dict:
    """Non-empty node parameters as dotted config keys."""
    out = {}
    for param, key in (('port', 'serial.port'), ('protocol', 'serial.protocol'), ('mocap_source', 'mocap.source'),
                       ('mocap_topic', 'mocap.topic'), ('qualisys_host', 'mocap.qualisys.host'),
                       ('qualisys_port', 'mocap.qualisys.port'), ('qualisys_body', 'mocap.qualisys.body')):
        if p[param]:
            out[key] = p[param]
    for param, key in (('tx_rate_hz', 'serial.tx_rate_hz'), ('command_timeout_s', 'safety.command_timeout_s'),
                       ('pose_timeout_s', 'safety.pose_timeout_s')):
        if p[param] > 0:
            out[key] = float(p[param])
    return out


def main(args: list[str] | None = None) -> int:
    ensure_local_dds()
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PoseStamped, TransformStamped
    from rclpy.clock import Clock as RosClock, ClockType
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Bool
    from std_srvs.srv import SetBool

    from flap_msgs_py.config import ConfigError
    from flap_msgs_py.contract import (ACTUATOR_COMMAND, BRIDGE_ARM, BRIDGE_STATUS, FRAME_BODY, FRAME_WORLD, IMU,
                                       POSE, TF, qos_profile, topic_qos)
    from flap_msgs_py.conversions import (joint_state_to_dict, make_pose_stamped, np_to_vector3, ns_to_stamp,
                                          pose_msg_to_np, rot_to_quaternion_msg, stamp_to_ns)

    from .config import load_bridge_config
    from .core import BridgeCore
    from .qualisys import QualisysClient
    from flap_msgs_py.realtime import apply_realtime_priority

    # The TX thread must get the GIL within a few ms even while a callback runs (default 5 ms slices).
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    rclpy.init(args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    node = Node('bridge_node')
    log = node.get_logger()
    p = {k: node.declare_parameter(k, v).value for k, v in PARAMETERS.items()}
    try:
        cfg = load_bridge_config(p['config'], _overrides(p))
    except ConfigError as exc:
        log.error(str(exc))
        node.destroy_node()
        rclpy.shutdown()
        return 2

    # Safety time: the node clock under use_sim_time (HIL: the simulator's time), else monotonic; the
    # inputs are judged on time.monotonic as well, and sim time arms only on a pty link (core.py).
    sim_time = bool(node.get_parameter('use_sim_time').value)
    clock = (lambda: node.get_clock().now().nanoseconds * 1e-9) if sim_time else None
    core = BridgeCore(cfg, log=lambda msg: log.info(msg), clock=clock, sim_time=sim_time)
    pose_pub = node.create_publisher(PoseStamped, POSE.name, topic_qos(POSE))
    imu_pub = node.create_publisher(Imu, IMU.name, topic_qos(IMU))
    status_pub = node.create_publisher(DiagnosticArray, BRIDGE_STATUS.name, topic_qos(BRIDGE_STATUS))
    tf_pub = node.create_publisher(TransformStamped, TF.name, topic_qos(TF))

    def publish_sample(stamp_ns: int, sample) -> None:
        if sample.dropout:
            log.warning(f'mocap dropout ({"body untracked" if not sample.valid else "frame gap"}; '
                        f'{core.processor.dropouts} so far)', throttle_duration_sec=1.0)
        if not sample.valid:
            return                                   # untracked: nothing to publish, safety already knows
        stamp_ns = max(0, stamp_ns)
        pose = make_pose_stamped(stamp_ns, FRAME_WORLD, sample.position_m, sample.R)
        pose_pub.publish(pose)
        tf = TransformStamped(header=pose.header, child_frame_id=FRAME_BODY)
        p = pose.pose.position
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = p.x, p.y, p.z
        tf.transform.rotation = pose.pose.orientation
        tf_pub.publish(tf)
        if sample.omega_body is None:
            return
        imu = Imu()
        imu.header.stamp = ns_to_stamp(stamp_ns)
        imu.header.frame_id = FRAME_BODY
        imu.orientation = rot_to_quaternion_msg(sample.R)
        imu.angular_velocity = np_to_vector3(sample.omega_body)
        imu.linear_acceleration_covariance[0] = -1.0      # REP-145: not measured
        imu_pub.publish(imu)

    def on_pose(msg: PoseStamped) -> None:
        import numpy as np
        try:
            pos, R = pose_msg_to_np(msg.pose)
        except ValueError:                           # zero / NaN quaternion: untracked
            pos, R = np.full(3, np.nan), np.full((3, 3), np.nan)
        t_ns = stamp_to_ns(msg.header.stamp)
        publish_sample(t_ns, core.on_mocap(t_ns, pos, R))

    live = {'command_rx': None, 'command_stamp': None}      # auto-arm: is the command stream live?

    def on_command(msg: JointState) -> None:
        live['command_rx'] = core.clock()
        live['command_stamp'] = stamp_to_ns(msg.header.stamp) * 1e-9
        try:
            values = joint_state_to_dict(msg)
        except ValueError as exc:
            log.warning(f'{ACTUATOR_COMMAND.name}: {exc}; message ignored', throttle_duration_sec=1.0)
            return
        rejected = core.on_command(values, live['command_stamp'])
        if rejected:
            log.warning(f'{ACTUATOR_COMMAND.name}: {rejected}', throttle_duration_sec=1.0)

    def on_arm_topic(msg: Bool) -> None:
        if msg.data:
            core.arm()
        else:
            core.disarm()

    def on_arm_service(request, response):
        if request.data:
            response.success, response.message = core.arm()
        else:
            core.disarm()
            response.success, response.message = True, 'disarmed'
        return response

    node.create_subscription(JointState, ACTUATOR_COMMAND.name, on_command, topic_qos(ACTUATOR_COMMAND))
    node.create_subscription(Bool, BRIDGE_ARM.name, on_arm_topic, topic_qos(BRIDGE_ARM))
    node.create_service(SetBool, BRIDGE_ARM.name, on_arm_service)

    qtm = None
    m = cfg['mocap']
    if m['source'] == 'ros':
        node.create_subscription(PoseStamped, m['topic'], on_pose, qos_profile('sensor'))
    else:
        q = m['qualisys']

        def on_qtm(t_src_ns, pos, R, _arrival_monotonic_s):
            publish_sample(node.get_clock().now().nanoseconds, core.on_mocap(t_src_ns, pos, R))

        qtm = QualisysClient(q['host'], q['port'], q['body'], on_qtm, version=q['version'], frames=q['frames'],
                             reconnect_period_s=q['reconnect_period_s'], log=lambda msg: log.info(msg))

    auto_arm = {'pending': bool(p['arm_on_ready']), 'ready_since': None}

    def not_live(now: float) -> bool:
        # HIL: the failsafe's command_timeout_s is widened to 1 s there, so a command merely "not stale"
        # can be the controllers' t = 0 output followed by a 1-2 s stall (their first real tick loads
        # the numba kernels on a loaded machine): arming then sent that one old command for 1 s, then
        # tripped the stale-command failsafe. Auto-arm waits until commands arrive, stamped, within
        # arm_ready_max_age_s of now, and the pose arrives as recently.
        age = p['arm_ready_max_age_s']
        if age <= 0.0:
            return False
        rx, st, pose = live['command_rx'], live['command_stamp'], core.safety.last_pose_s
        return rx is None or st is None or pose is None or now - rx > age or now - st > age or now - pose > age

    def on_auto_arm_timer() -> None:
        if not auto_arm['pending']:
            return
        now = core.clock()
        if now <= 0.0 or core.safety.ready(now) is not None or not_live(now):   # ROS time not started, not ready
            auto_arm['ready_since'] = None
            return
        if auto_arm['ready_since'] is None:
            auto_arm['ready_since'] = now
        if now - auto_arm['ready_since'] >= p['arm_ready_hold_s']:
            ok, why = core.arm(now)
            if ok:
                auto_arm['pending'] = False
                log.info(f'armed (arm_on_ready, inputs fresh for {p["arm_ready_hold_s"]} s)')

    def on_status_timer() -> None:
        values = core.status()
        if qtm is not None:
            values['qualisys_connected'] = str(qtm.connected)
            values['qualisys_error'] = qtm.last_error
        st = DiagnosticStatus()
        st.name = 'flap_bridge'
        st.hardware_id = values['port']
        bad = values['state'] == 'failsafe' or values['connected'] != 'True'
        st.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
        st.message = f'{values["state"]}: {values["reason"]}'
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = node.get_clock().now().to_msg()
        arr.status = [st]
        status_pub.publish(arr)

    # Steady-clock timers: status and auto-arm run on wall time even before /clock (use_sim_time) starts.
    steady = RosClock(clock_type=ClockType.STEADY_TIME)
    node.create_timer(1.0 / cfg['status_rate_hz'], on_status_timer, clock=steady)
    if auto_arm['pending']:
        node.create_timer(1.0 / cfg['serial']['tx_rate_hz'], on_auto_arm_timer, clock=steady)
    # Startup objects (modules, messages, the node) go to GC's permanent generation: a later full
    # collection only walks what was made since (one took 15-20 ms of interpreter lock after arming).
    gc.collect()
    gc.freeze()
    # Real-time priority for the whole process (config serial.realtime_priority), before the TX,
    # executor and Qualisys threads exist, so they inherit it.
    core.realtime = apply_realtime_priority(cfg['serial']['realtime_priority'])
    if core.realtime.startswith('not permitted'):
        log.warning(f'realtime priority {cfg["serial"]["realtime_priority"]} {core.realtime}: the TX timing '
                    'then depends on the load of this machine')
    elif core.realtime != 'off':
        log.info(f'realtime priority: {core.realtime}')
    core.start()
    if qtm is not None:
        qtm.start()
    # ONE executor thread. A MultiThreadedExecutor (spin thread + a worker pool) kept three Python
    # threads handing the interpreter lock to each other; CPython's waiting thread only asks for the
    # lock when it did not change hands during its wait, so the TX thread got no turn for 50-250 ms
    # (frames 0.27 s apart, the receiver's 70 ms signal loss). The callbacks are short and in one
    # mutually exclusive group anyway: one thread loses nothing.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    try:
        stop.wait()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        log.info('shutting down: failsafe frames, then closing the port')
        core.disarm(reason='node shutting down')
        time.sleep(3.0 / cfg['serial']['tx_rate_hz'])
        core.stop()
        if qtm is not None:
            qtm.stop()
        executor.shutdown(timeout_sec=2.0)
        spin.join(2.0)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
