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
}


def main(args: list[str] | None = None) -> int:
    ensure_local_dds()
    import rclpy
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

    def on_values(values, failsafe, _now_s):
        if holding['on']:
            if failsafe or not values.get(JOINT_FLAP_FREQUENCY, 0.0) > 0.0:
                return
            holding['on'] = False
            log.info('first armed frame: the simulator takes its commands from the RC link now')
        if failsafe:
            log.warning('RC signal lost: failsafe (motor stop, servos neutral)')
        pub.publish(make_joint_state(node.get_clock().now().nanoseconds, values))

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
        log.info(f'RC receiver: {rx.frames} frames, {rx.parser.dropped_bytes} bytes dropped')
        executor.shutdown(timeout_sec=2.0)
        spin.join(2.0)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
