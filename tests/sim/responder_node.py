"""A small real rclpy node that answers the simulator's lockstep ticks (test helper, not a mock).

For each /flap/pose sample stamped s it publishes /flap/actuators/command stamped s + period (the next
control tick), with a frequency from the pose's height: flap_frequency = f0 + gain (z_ref - z), and a
left bias from x. The tick at 0 is answered when /clock says 0. Every command it sent is written as
JSON lines to `out` when it stops (SIGINT from the test, or the simulator's final status).

    python tests/sim/responder_node.py --out cmds.jsonl [--period 0.01] [--f0 15] [--gain 20]
"""
import argparse
import json
import signal
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--out', required=True)
    ap.add_argument('--period', type=float, default=0.01)
    ap.add_argument('--f0', type=float, default=15.0)
    ap.add_argument('--gain', type=float, default=20.0)
    ap.add_argument('--z-ref', type=float, default=1.5)
    args = ap.parse_args()
    from flap_msgs_py.env import ensure_local_dds
    ensure_local_dds()
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from flap_msgs_py import contract
    from flap_msgs_py.conversions import make_joint_state, stamp_to_ns

    rclpy.init()
    node = rclpy.create_node('lockstep_responder')
    period_ns = int(round(args.period * 1e9))
    pub = node.create_publisher(JointState, contract.ACTUATOR_COMMAND.name, contract.topic_qos(contract.ACTUATOR_COMMAND))
    sent = []
    answered = set()
    state = {'done': False}

    def answer(t_ns, values):
        if t_ns in answered:
            return
        answered.add(t_ns)
        pub.publish(make_joint_state(t_ns, values))
        sent.append([t_ns, values])

    def on_pose(msg):
        s = stamp_to_ns(msg.header.stamp)
        p = msg.pose.position
        answer(s + period_ns, {'flap_frequency': args.f0 + args.gain * (args.z_ref - p.z),
                               'wing_bias_left': max(-0.5, min(0.5, 2.0 * p.x))})

    def on_clock(msg):
        if stamp_to_ns(msg.clock) == 0:
            answer(0, {'flap_frequency': args.f0, 'wing_bias_left': 0.0})

    def on_status(msg):
        if msg.status and msg.status[0].message.startswith('ended'):
            state['done'] = True

    node.create_subscription(PoseStamped, contract.POSE.name, on_pose, contract.topic_qos(contract.POSE))
    node.create_subscription(Clock, contract.CLOCK.name, on_clock, contract.topic_qos(contract.CLOCK))
    node.create_subscription(DiagnosticArray, contract.SIM_STATUS.name, on_status, contract.topic_qos(contract.SIM_STATUS))
    signal.signal(signal.SIGTERM, lambda *a: state.update(done=True))
    try:
        while rclpy.ok() and not state['done']:
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    with open(args.out, 'w') as fh:
        for t, v in sent:
            fh.write(json.dumps([t, v]) + '\n')
    node.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
