"""rc_receiver_node: the simulator's RC receiver for hardware-in-the-loop runs (see rc_receiver.py).

    ros2 run flap_bridge rc_receiver_node --ros-args -p link:=/tmp/flap_hil/ttyRC \
        -p output_topic:=/flap/hil/actuators/command

Creates a pseudo-terminal whose slave is linked at `link` (the bridge_node's `port`), decodes the RC
frames the bridge writes there with the inverse channel map of config/bridge.yaml and publishes the
joint values as sensor_msgs/JointState on `output_topic` (the sim_node's /flap/actuators/command
remapped there), one message per frame; on signal loss (no frame for signal_loss_s) it publishes
the failsafe values once (motor stop, servos neutral), like a real receiver's failsafe.
Parameters: config, link, device (read a real serial device instead of a pty), output_topic,
protocol ('' = bridge.yaml's), signal_loss_s, hold_until_armed (HIL start: publish nothing until the
first frame with the motor running, i.e. until the bridge arms, so a scenario that starts in hover
keeps its own initial commands meanwhile, like a robot held at hover by hand until it is armed;
from then on every frame and every signal loss is published).

Paced mode (`pace_period_s` > 0; the HIL graph, with sim_node in lockstep pacing): the simulated world
waits for the controllers' compute instead of racing it. The node watches the controllers'
/flap/actuators/command stamps (only as a clock: no value is taken from there) and answers each
control tick t of the simulator (lets it step past t) once every name in `pace_names` has been
commanded with a stamp >= t - `pace_lag_ticks` periods (one: the attitude node computes tick t from
rates derived from the pose stamped t, which the simulator publishes 5 ms after t, so waiting for
tick t itself would deadlock; or after `pace_timeout_s` of wall time without that: the sim goes on) with ONE message stamped t
carrying what the RC link delivers: the newest decoded frame (or the failsafe values after a signal
loss); while holding (hold_until_armed, before the first armed frame) the scenario's start commands
instead: `hold_values` (flap_frequency at the robot's f_hover, servos 0). The frames, their 50 Hz
wall-time rate, the 70 ms signal loss and the decoding are unchanged: only the world's clock waits.
Why: on a loaded 2-core machine the simulator under realtime pacing ran behind wall time and caught
up in bursts (0.25 s of sim time in 0.16 s of wall time) while the control nodes, sharing the CPUs,
fell 0.1-0.9 s of sim time behind it: the robot flew those stretches on old commands and was lost.
"""
from __future__ import annotations

import signal
import sys
import threading

from flap_msgs_py.env import ensure_local_dds

PARAMETERS = {
    'config': 'bridge.yaml',
    'link': '/tmp/flap_hil/ttyRC',
    'device': '',
    'output_topic': '/flap/hil/actuators/command',
    'protocol': '',
    'signal_loss_s': 0.07,
    'hold_until_armed': False,
    'pace_period_s': 0.0,
    'pace_names': ['wing_bias_left', 'wing_bias_right', 'rudder', 'flap_frequency'],
    'pace_timeout_s': 0.5,
    'pace_lag_ticks': 1,
    'hold_robot': 'default',
}


def main(args: list[str] | None = None) -> int:
    ensure_local_dds()
    import rclpy
    from rclpy.clock import Clock as RosClock, ClockType
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState

    from flap_msgs_py.config import ConfigError
    from flap_msgs_py.contract import ACTUATOR_COMMAND, topic_qos
    from flap_msgs_py.conversions import make_joint_state

    from .channel_map import ChannelMap
    from .config import load_bridge_config
    from .core import protocol_from_config
    from .rc_receiver import RcReceiver

    rclpy.init(args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    node = rclpy.create_node('rc_receiver_node')
    log = node.get_logger()
    p = {k: node.declare_parameter(k, v).value for k, v in PARAMETERS.items()}
    try:
        cfg = load_bridge_config(p['config'], {'serial.protocol': p['protocol']} if p['protocol'] else None)
        cmap = ChannelMap.from_dict(cfg['channels'])
        proto = protocol_from_config(cfg['serial'])
        if not p['signal_loss_s'] > 0:
            raise ConfigError(f'rc_receiver_node: parameter signal_loss_s={p["signal_loss_s"]}: expected > 0 s')
    except ConfigError as exc:
        log.error(str(exc))
        node.destroy_node()
        rclpy.shutdown()
        return 2
    pub = node.create_publisher(JointState, p['output_topic'], topic_qos(ACTUATOR_COMMAND))

    from flap_msgs_py.contract import JOINT_FLAP_FREQUENCY
    holding = {'on': bool(p['hold_until_armed'])}

    pace_ns = int(round(p['pace_period_s'] * 1e9))
    lock = threading.Lock()
    link_values: dict = {}                       # paced: what the link delivers now (newest frame / failsafe)
    hold_values: dict = {}
    if pace_ns > 0:
        from flap_control.robot_params import load_robot_params
        hold_values = {n: 0.0 for n in p['pace_names'] if n != JOINT_FLAP_FREQUENCY}
        hold_values[JOINT_FLAP_FREQUENCY] = float(load_robot_params(p['hold_robot']).f_hover_hz)

    def on_values(values, failsafe, _now_s):
        if holding['on']:
            if failsafe or not values.get(JOINT_FLAP_FREQUENCY, 0.0) > 0.0:
                return
            holding['on'] = False
            log.info('first armed frame: the simulator takes its commands from the RC link now')
        if failsafe:
            log.warning('RC signal lost: failsafe (motor stop, servos neutral)')
        if pace_ns > 0:
            with lock:
                link_values.clear()
                link_values.update(values)
            return
        pub.publish(make_joint_state(node.get_clock().now().nanoseconds, values))

    # ---- paced mode: let the simulator step past tick t once the controllers have commanded tick t - lag
    import time as _time
    lag_ns = int(p['pace_lag_ticks']) * pace_ns
    pace = {'answered': -1, 'tick': None, 'since': 0.0, 'timeouts': 0, 'ticks': 0, 'zero_wall': -1e9}
    newest: dict = {n: -1 for n in p['pace_names'] if n}     # joint name -> newest commanded stamp (ns)

    def answer(t_ns: int) -> None:
        with lock:
            values = dict(hold_values if holding['on'] else link_values)
        if not values:                          # armed but no frame decoded yet: nothing new to deliver
            values = dict(hold_values)
        pub.publish(make_joint_state(t_ns, values))
        pace['answered'] = t_ns
        pace['ticks'] += 1

    def try_answer() -> None:
        now_ns = node.get_clock().now().nanoseconds
        wall = _time.monotonic()
        if now_ns <= 0:
            # t = 0 (or /clock not started, indistinguishable): the start values, repeated every 0.1 s
            # so a sim that subscribed late still gets its answer for t = 0
            if wall - pace['zero_wall'] > 0.1:
                pace['zero_wall'] = wall
                answer(0)
            return
        t = (now_ns // pace_ns) * pace_ns
        if t <= pace['answered']:
            return
        if pace['tick'] != t:
            pace['tick'], pace['since'] = t, wall
        if all(v >= t - lag_ns for v in newest.values()):
            answer(t)
        elif wall - pace['since'] > p['pace_timeout_s']:
            pace['timeouts'] += 1
            log.warning(f'paced: the controllers had not commanded t = {(t - lag_ns) * 1e-9:.3f} s after '
                        f'{p["pace_timeout_s"]} s (wall); the sim goes on with the link\'s values '
                        f'({pace["timeouts"]} so far)', throttle_duration_sec=1.0)
            answer(t)

    def on_command(msg: JointState) -> None:
        from flap_msgs_py.conversions import stamp_to_ns
        st = stamp_to_ns(msg.header.stamp)
        for n in msg.name:
            if n in newest and st > newest[n]:
                newest[n] = st
        try_answer()

    if pace_ns > 0:
        node.create_subscription(JointState, ACTUATOR_COMMAND.name, on_command, topic_qos(ACTUATOR_COMMAND))
        node.create_timer(0.002, try_answer, clock=RosClock(clock_type=ClockType.STEADY_TIME))

    rx = RcReceiver(proto, cmap, on_values, link=p['link'], device=p['device'], signal_loss_s=p['signal_loss_s'])
    path = rx.open()
    log.info(f'RC receiver ({proto.name}) reading {path}; publishing {p["output_topic"]}')
    rx.start()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    try:
        stop.wait()
    finally:
        rx.stop()
        log.info(f'RC receiver: {rx.frames} frames, {rx.parser.dropped_bytes} bytes dropped'
                 + (f'; paced {pace["ticks"]} ticks, {pace["timeouts"]} answered on timeout' if pace_ns > 0 else ''))
        executor.shutdown(timeout_sec=2.0)
        spin.join(2.0)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
