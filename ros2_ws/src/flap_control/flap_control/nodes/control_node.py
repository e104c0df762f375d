"""control_node: the five control nodes composed into one process (closed_loop.yaml layout:=composed).

The filter, ESO, reference, trajectory and attitude units run in one rclpy node with one executor,
wired by flap_control.stack.ControlStack, the in-process bus of the embedded runner: a record one unit
publishes reaches the units subscribed to its topic by a direct call (intra-process delivery, as in
rclcpp composition), and every topic still goes out over DDS for the simulator, the recorder and any
other subscriber. Only /flap/imu, /flap/pose and /clock come in over DDS, each decoded once.

Ticks: the control tick is computed on the first /flap/imu, /flap/pose or /clock message stamped at
or after each control period boundary (as reference_node); a tick held for its pose is released after
reference_node.pose_wait_wall_s of wall time without input (units.ReferenceTrigger.on_wall).

Parameters: every key of control.yaml's node blocks, named `<node>.<key>` (e.g. `attitude_node.controller`,
`trajectory_node.u_t1.K_p`; the task is `reference_node.task`), and `robot`.
"""
from __future__ import annotations

import sys
import time

from .unit_node import EXTRA, control_process, declare_node_params, make_publisher, quiet_on_stop, serve

MEMBERS = ('filter_node', 'eso_node', 'reference_node', 'trajectory_node', 'attitude_node')


@quiet_on_stop
def main(argv=None) -> int:
    from flap_msgs_py import contract as C
    from rclpy.clock import Clock, ClockType
    from rcl_interfaces.msg import ParameterDescriptor
    from rosgraph_msgs.msg import Clock as ClockMsg

    from flap_msgs_py.config import ConfigError

    from .. import messages as M
    from ..robot_params import load_robot_params
    from ..stack import ControlStack
    from ..tasks import make_task
    from ..units import ReferenceTrigger
    from .unit_node import _msg_class

    with control_process('control_node', argv) as node:
        log = node.get_logger()
        try:
            params = {m: declare_node_params(node, m, prefix=f'{m}.') for m in MEMBERS}
            robot = node.declare_parameter('robot', EXTRA['robot'], ParameterDescriptor(dynamic_typing=True)).value
            stack = ControlStack(params, make_task(params['reference_node']['task']), load_robot_params(robot))
        except (ConfigError, ValueError) as exc:
            log.fatal(str(exc))
            return 2
        topics = sorted({t for u in stack.units for t in u.outputs()} | {C.ACTUATOR_COMMAND.name})
        publish_msg = make_publisher(node, topics)

        def publish(items):
            # the actuator command first (stable sort): the simulator or the bridge waits for it, the
            # other topics are for the log and the viewers
            for topic, msg in sorted(items, key=lambda item: item[0] != C.ACTUATOR_COMMAND.name):
                publish_msg(topic, msg)

        def on_imu(msg):
            t = M.stamp_ns(msg.header)
            publish(stack.on_imu(t, msg) + stack.on_tick(t))

        def on_pose(msg):
            t = M.stamp_ns(msg.header)
            publish(stack.on_pose(t, msg) + stack.on_tick(t))

        def on_clock(msg):
            t = M.clock_ns(msg)
            publish(stack.on_time(t) + stack.on_tick(t))

        for topic, cls, cb in ((C.IMU, _msg_class(C.IMU.type), on_imu), (C.POSE, _msg_class(C.POSE.type), on_pose)):
            node.create_subscription(cls, topic.name, cb, C.topic_qos(topic))
        if node.get_parameter('use_sim_time').value:
            node.create_subscription(ClockMsg, C.CLOCK.name, on_clock, C.topic_qos(C.CLOCK))
        trigger = ReferenceTrigger(stack.reference, params['reference_node']['control_period_s'])

        def on_wall():
            held = stack.reference.pending_ns
            items = trigger.on_wall(time.monotonic())
            if items:
                log.warning(f'tick at t = {held * 1e-9:.3f} s released on wall time without its due pose')
                publish(stack.release(items))

        node.create_timer(trigger.wall_period_s(), on_wall, clock=Clock(clock_type=ClockType.STEADY_TIME))
        log.info(f'control_node up: {stack.describe()}; out {topics}')
        serve(node)
    return 0


if __name__ == '__main__':
    sys.exit(main())
