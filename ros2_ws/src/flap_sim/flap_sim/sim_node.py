"""sim_node: the Simulator as a ROS 2 node (thin: parameters in, commands in, messages out).

Parameters (config/graphs/sim.yaml): scenario (name or path), pacing ('' = the scenario's;
realtime | lockstep | free), duration_s (<= 0: the scenario's), seed (< 0: the scenario's),
control_period_s (lockstep tick), lockstep_required (command names each tick must answer; empty:
any command stamped with the tick), lockstep_timeout_s, lockstep_on_timeout (hold | abort),
wait_for_subscribers (publish nothing until /flap/sim/status has this many subscribers, e.g. the
recorder; 0 = don't wait), wait_for (entries 'TOPIC:N': also wait until TOPIC has N subscribers in
the graph, e.g. ['/flap/pose:2', '/flap/imu:1'] so the control nodes' sensor subscriptions are
matched before t = 0; TOPIC may be any contract topic, e.g. '/flap/odom:1' waits for the trajectory
node), wait_for_recorder (true: when a node named 'recorder' is in the graph, each wait_for count
grows by one, because the recorder subscribes to every contract topic: so the control nodes'
outputs are matched to the recorder too and the bag has them from t = 0), wait_timeout_s (then it
starts anyway, with a warning), start_settle_s (s of wall time after the waits, before t = 0: the
nodes' subscriptions to each other, which sim_node cannot see matched, get this long to match).

Subscribes /flap/actuators/command (JointState, merged by name; unknown names and NaN rejected
with a warning, the last good value kept). Publishes /clock and every topic of messages.SimOutputs.
Lockstep: after publishing the state of a control tick t, the node waits until commands stamped t
arrived for every required name, then steps on; on timeout it holds the last commands (warning) or
aborts. In lockstep a command takes effect at the step its stamp names (not when it happens to
arrive), so runs are repeatable; in realtime and free pacing it takes effect at once. Exits 0 when the scenario's duration is reached, 1 on any other end.
"""
from __future__ import annotations

import sys
import time

from flap_msgs_py import contract
from flap_msgs_py.conversions import joint_state_to_dict, stamp_to_ns
from flap_msgs_py.env import ensure_local_dds

PARAMS = {'scenario': 'hover_open_loop', 'pacing': '', 'duration_s': 0.0, 'seed': -1, 'control_period_s': 0.01,
          'lockstep_required': [''], 'lockstep_timeout_s': 5.0, 'lockstep_on_timeout': 'abort',
          'wait_for_subscribers': 0, 'wait_for': [''], 'wait_for_recorder': False, 'wait_timeout_s': 10.0,
          'start_settle_s': 0.5}
RECORDER_NODE = 'recorder'       # flap_msgs_py.launcher.RECORDER_NAME


def main(argv: list[str] | None = None) -> int:
    ensure_local_dds()
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from .messages import SimOutputs
    from .scenario import PACING_MODES, load_scenario
    from .simulator import Simulator
    from flap_msgs_py.bag import message_class

    rclpy.init(args=argv if argv is not None else sys.argv)
    node = Node('sim_node')
    p = {k: node.declare_parameter(k, v).value for k, v in PARAMS.items()}
    log = node.get_logger()
    sc = load_scenario(p['scenario'], duration_s=p['duration_s'] if p['duration_s'] > 0 else None,
                       seed=p['seed'] if p['seed'] >= 0 else None)
    pacing = p['pacing'] or sc.raw['pacing']
    if pacing not in PACING_MODES:
        log.error(f'parameter pacing: {pacing!r} is not one of {PACING_MODES}. Fix: set pacing to one of them')
        return 2
    if p['lockstep_on_timeout'] not in ('hold', 'abort'):
        log.error("parameter lockstep_on_timeout: use 'hold' or 'abort'")
        return 2
    sim = Simulator(scenario=sc)
    outputs = SimOutputs(sim)
    pubs = {}

    def publisher(topic: str):
        pub = pubs.get(topic)
        if pub is None:
            t = contract.TOPICS_BY_NAME.get(topic)
            if t is None and topic.startswith(contract.AERO_WRENCH.name + '/'):
                t = contract.AERO_WRENCH
            pub = pubs[topic] = node.create_publisher(message_class(t.type), topic, contract.topic_qos(t))
        return pub

    for t in (contract.CLOCK, contract.POSE, contract.IMU, contract.SIM_STATUS):
        publisher(t.name)
    required = [n for n in p['lockstep_required'] if n]
    answered: dict = {}          # tick stamp -> set of names seen
    pending: list = []           # lockstep: (stamp, arrival, values) not yet due

    def on_command(msg: JointState):
        try:
            values = joint_state_to_dict(msg)
        except ValueError as exc:
            log.warning(f'/flap/actuators/command rejected: {exc}')
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if pacing == 'lockstep':
            pending.append((stamp, len(pending), values))     # applied when sim time reaches the stamp
        else:
            apply(values)
        answered.setdefault(stamp, set()).update(values)

    def apply(values):
        for name, why in sim.set_commands(values).items():
            log.warning(f'/flap/actuators/command: {why}')

    def apply_pending():
        if not pending:
            return
        pending.sort()
        while pending and pending[0][0] <= sim.time_ns:
            apply(pending.pop(0)[2])

    node.create_subscription(JointState, contract.ACTUATOR_COMMAND.name, on_command,
                             contract.topic_qos(contract.ACTUATOR_COMMAND))
    waits = []
    if p['wait_for_subscribers'] > 0:
        waits.append((contract.SIM_STATUS.name, int(p['wait_for_subscribers']), False))
    for entry in p['wait_for']:
        if not entry:
            continue
        topic, _, n = entry.rpartition(':')
        if not topic or not n.isdigit() or (topic not in contract.TOPICS_BY_NAME and
                                             not topic.startswith(contract.AERO_WRENCH.name + '/')):
            log.error(f"parameter wait_for: entry {entry!r} is not 'TOPIC:N' with a contract topic. "
                      "Fix: e.g. '/flap/pose:2'")
            return 2
        waits.append((topic, int(n), True))
    own = set(contract.SIM_ONLY_TOPICS) | {contract.CLOCK.name, contract.POSE.name, contract.IMU.name}

    def subscribers(topic: str) -> int:
        # a topic sim_node publishes: its publisher's matched subscriptions; else the graph's count
        if topic in own or topic.startswith(contract.AERO_WRENCH.name + '/'):
            return publisher(topic).get_subscription_count()
        return node.count_subscribers(topic)

    def wanted(n: int, grows: bool) -> int:
        return n + (1 if grows and recorder[0] else 0)

    recorder = [False]
    if waits:
        deadline = time.monotonic() + p['wait_timeout_s']
        while True:
            if p['wait_for_recorder'] and not recorder[0]:
                recorder[0] = RECORDER_NODE in node.get_node_names()
            if all(subscribers(t) >= wanted(n, g) for t, n, g in waits):
                break
            if time.monotonic() > deadline:
                missing = {t: f'{subscribers(t)}/{wanted(n, g)}' for t, n, g in waits
                           if subscribers(t) < wanted(n, g)}
                log.warning(f'wait: subscribers after {p["wait_timeout_s"]} s: {missing}; starting anyway')
                break
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(p['start_settle_s'])   # let the subscriptions between the other nodes match too
    log.info(f'scenario {sc.name}: robot {sim.robot.name}, {sc.duration_s:g} s, seed {sim.seed}, pacing {pacing}')
    tick_steps = max(1, int(round(p['control_period_s'] / sim.dt_s)))

    from flap_msgs_py.cdr.encoders import Serialized

    def publish_due():
        # fixed-layout messages go out as CDR bytes (rclpy publish_raw), the rest as messages
        for topic, _t, msg in outputs.due(raw=True):
            publisher(topic).publish(msg.data if isinstance(msg, Serialized) else msg)

    def wait_for_tick(t_ns: int) -> bool:
        deadline = time.monotonic() + p['lockstep_timeout_s']
        while True:
            got = answered.get(t_ns, set())
            if (got and not required) or (required and set(required) <= got):
                for k in [k for k in answered if k <= t_ns]:
                    del answered[k]
                return True
            if time.monotonic() > deadline:
                return False
            rclpy.spin_once(node, timeout_sec=0.001)

    wall0 = time.monotonic()
    code = 0
    try:
        publish_due()
        while not sim.done and rclpy.ok():
            if pacing == 'lockstep' and sim.step_count % tick_steps == 0:
                if not wait_for_tick(sim.time_ns):
                    msg = f'lockstep: no command for the tick at t = {sim.time_s:.3f} s within {p["lockstep_timeout_s"]} s'
                    if p['lockstep_on_timeout'] == 'abort':
                        log.error(msg + '; aborting')
                        sim.abort(msg)
                        break
                    log.warning(msg + '; holding the last commands')
            else:
                rclpy.spin_once(node, timeout_sec=0.0)
            apply_pending()
            outputs.prepare()
            sim.step()
            publish_due()
            if pacing == 'realtime':
                lag = sim.time_s - (time.monotonic() - wall0)
                if lag > 0:
                    time.sleep(lag)
        # (the state after the last step went out in the loop: publishing due() again at the same step
        # would repeat every periodic sample stamped with the end time)
        pubs[contract.SIM_STATUS.name].publish(outputs.status())
        log.info(f'ended: {sim.end_reason}: {sim.end_detail}')
        code = 0 if sim.success else 1
        time.sleep(0.3)          # let reliable subscribers take the last messages
    except KeyboardInterrupt:
        code = 0
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
