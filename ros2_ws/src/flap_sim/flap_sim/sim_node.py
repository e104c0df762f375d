"""sim_node: the Simulator as a ROS 2 node (thin: parameters in, commands in, messages out).

Parameters (config/graphs/sim.yaml): scenario (name or path), robot ('' = the scenario's; a robot
config name or path flies that robot instead), pacing ('' = the scenario's;
realtime | lockstep | free), duration_s (<= 0: the scenario's), seed (< 0: the scenario's),
control_period_s (lockstep tick), lockstep_required (command names each tick must answer; '*' = every
command the robot listens to; empty: any command stamped with the tick), lockstep_timeout_s, lockstep_on_timeout (hold | abort),
wait_for_subscribers (publish nothing until /flap/sim/status has this many subscribers, e.g. the
recorder; 0 = don't wait; while no node named 'recorder' is in the graph, this wait ends after
config/sim.yaml's node.status_wait), wait_for (entries 'TOPIC:N': also wait until TOPIC has N subscribers in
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
arrive), so runs are repeatable; in realtime and free pacing it takes effect at once (the decisions:
pacing.Pacer and pacing.StartGate). Exits 0 when the scenario's duration is reached, 1 on any other end.
"""
from __future__ import annotations

import math
import sys
import time

from flap_msgs_py import contract
from flap_msgs_py.env import ensure_local_dds
from flap_msgs_py.errors import USER_ERROR_EXIT, one_line, report_errors, user_error_types
from flap_msgs_py.stop import StopSignals, quiet_on_stop

PARAMS = {'scenario': 'hover_open_loop', 'robot': '', 'pacing': '', 'duration_s': 0.0, 'seed': -1, 'control_period_s': 0.01,
          'lockstep_required': [''], 'lockstep_timeout_s': 5.0, 'lockstep_on_timeout': 'abort',
          'wait_for_subscribers': 0, 'wait_for': [''], 'wait_for_recorder': False, 'wait_timeout_s': 10.0,
          'start_settle_s': 0.5}
RECORDER_NODE = 'recorder'       # flap_msgs_py.graph.RECORDER_NAME
WAIT_SPIN_S = 0.05               # executor round while waiting for subscribers (s)
END_LINGER_S = 0.3               # after the last message: reliable subscribers take it (s)
LAG_WARN_PERIOD_S = 1.0          # realtime: at most one lag warning per this much wall time (s)


def _is_wrench(topic: str) -> bool:
    return topic.startswith(contract.AERO_WRENCH.name + '/')


class _Publishers:
    """One publisher per topic the simulator writes, made on first use."""

    def __init__(self, node, message_class):
        self._node, self._cls, self._pubs = node, message_class, {}

    def __call__(self, topic: str):
        pub = self._pubs.get(topic)
        if pub is None:
            t = contract.AERO_WRENCH if _is_wrench(topic) else contract.TOPICS_BY_NAME[topic]
            pub = self._pubs[topic] = self._node.create_publisher(self._cls(t.type), topic, contract.topic_qos(t))
        return pub


class _SimShell:
    """The Simulator and its pacing wired to one rclpy node: commands in, messages out."""

    def __init__(self, node, p: dict, sc, mode: str, waits: list, stop: StopSignals):
        from flap_msgs_py.bag import message_class
        from flap_msgs_py.conversions import joint_state_to_dict, stamp_to_ns
        from sensor_msgs.msg import JointState

        from .messages import SimOutputs
        from .pacing import Pacer
        from .simulator import Simulator
        self.node, self.p, self.log, self.waits = node, p, node.get_logger(), waits
        self._stamp_ns, self._joint_values = stamp_to_ns, joint_state_to_dict
        self.stop = stop
        self._lag_warned = -math.inf
        self.sim = Simulator(scenario=sc)
        self.outputs = SimOutputs(self.sim)
        self.publisher = _Publishers(node, message_class)
        for t in (contract.CLOCK, contract.POSE, contract.IMU, contract.SIM_STATUS):
            self.publisher(t.name)
        self.own = set(contract.SIM_ONLY_TOPICS) | {contract.CLOCK.name, contract.POSE.name, contract.IMU.name}
        required = [n for r in p['lockstep_required'] for n in (self.sim.robot.command_names if r == '*' else (r,))]
        self.pacer = Pacer(mode, int(round(p['control_period_s'] / self.sim.dt_s)), required, p['lockstep_timeout_s'])
        self._commands = node.create_subscription(JointState, contract.ACTUATOR_COMMAND.name, self.on_command,
                                                  contract.topic_qos(contract.ACTUATOR_COMMAND))
        from flap_msgs_py.executor import make_executor
        self.executor = make_executor(node)

    def apply(self, values: dict) -> None:
        for name, why in self.sim.set_commands(values).items():
            self.log.warning(f'/flap/actuators/command: {why}')

    def on_command(self, msg) -> None:
        try:
            values = self.pacer.on_command(self._stamp_ns(msg.header.stamp), self._joint_values(msg))
        except ValueError as exc:
            self.log.warning(f'/flap/actuators/command rejected: {exc}')
            return
        if values is not None:
            self.apply(values)

    def spin(self, timeout_s: float) -> None:
        """The pacer's wait. timeout 0: take the waiting commands (poll). Realtime: sleep, then poll
        (a command can only act at the next step, so waking for it earlier changes nothing). Otherwise
        (lockstep, the start gate): one executor round, which wakes as soon as a message comes."""
        self.stop.check()
        if timeout_s <= 0.0:
            self.poll()
        elif self.pacer.mode == 'realtime':
            time.sleep(timeout_s)
            self.poll()
        else:
            self.executor.spin_once(timeout_sec=timeout_s)

    def poll(self) -> None:
        """Take every command waiting on /flap/actuators/command straight from the subscription, in
        arrival order. One take is ~10 us of CPU where one executor round (spin_once) costs ~200 us: the
        executor rebuilds its wait set from every entity of the node each time, in Python, and the
        step loop polls once per 1 ms step."""
        sub = self._commands
        while True:
            with sub.handle:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
            if got is None:
                return
            self.on_command(got[0])

    def check_lag(self, sim_time_s: float) -> None:
        """Realtime: warn, at most once a second of wall time, while the simulation lags the wall clock
        by more than node.lag_warning."""
        bound = self.sim.settings['node']['lag_warning']
        lag = self.pacer.lag_s(sim_time_s)
        now = time.monotonic()
        if bound > 0.0 and lag > bound and now - self._lag_warned >= LAG_WARN_PERIOD_S:
            self._lag_warned = now
            self.log.warning(f'realtime: t = {sim_time_s:.2f} s is {lag:.2f} s behind the wall clock: this machine '
                             f'does not give the graph the CPU it needs (other load, or the per_node layout)')

    def serve(self) -> None:
        """One non-blocking executor round (parameter and other services of the node), once per tick."""
        self.executor.spin_once(timeout_sec=0.0)

    def subscribers(self, topic: str) -> int:
        """A topic sim_node publishes: its publisher's matched subscriptions; else the graph's count."""
        if topic in self.own or _is_wrench(topic):
            return self.publisher(topic).get_subscription_count()
        return self.node.count_subscribers(topic)

    def wait_for_start(self) -> None:
        from .pacing import StartGate
        if not self.waits:
            return
        p = self.p
        gate = StartGate(self.waits, p['wait_timeout_s'], contract.SIM_STATUS.name,
                         self.sim.settings['node']['status_wait'], with_recorder=p['wait_for_recorder'])
        while (state := gate.poll(self.subscribers, RECORDER_NODE in self.node.get_node_names())) == 'wait':
            self.spin(WAIT_SPIN_S)
        if state == 'timeout':
            self.log.warning(f'wait: subscribers after {p["wait_timeout_s"]} s: {gate.missing(self.subscribers)}; '
                             'starting anyway')
        time.sleep(p['start_settle_s'])   # let the subscriptions between the other nodes match too

    def publish_due(self) -> None:
        """Fixed-layout messages go out as CDR bytes (rclpy publish_raw), the rest as messages."""
        from flap_msgs_py.cdr.encoders import Serialized
        for topic, _t, msg in self.outputs.due(raw=True):
            self.publisher(topic).publish(msg.data if isinstance(msg, Serialized) else msg)

    def run(self) -> int:
        """Step to the end; 0 when the scenario's duration was reached."""
        import rclpy
        sim, pacer, p = self.sim, self.pacer, self.p
        pacer.start()
        self.publish_due()
        while not sim.done and rclpy.ok():
            if not pacer.before_step(sim.step_count, sim.time_ns, self.spin):
                msg = f'lockstep: no command for the tick at t = {sim.time_s:.3f} s within {p["lockstep_timeout_s"]} s'
                if p['lockstep_on_timeout'] == 'abort':
                    self.log.error(msg + '; aborting')
                    sim.abort(msg)
                    break
                self.log.warning(msg + '; holding the last commands')
            for values in pacer.due_commands(sim.time_ns):
                self.apply(values)
            if not pacer.lockstep and sim.step_count % pacer.tick_steps == 0:
                self.serve()          # (lockstep: the tick's wait is an executor round already)
                self.check_lag(sim.time_s)
            self.outputs.prepare()
            sim.step()
            self.publish_due()
            pacer.wait(sim.time_s, self.spin)
        # (the state after the last step went out in the loop: publishing due() again at the same step
        # would repeat every periodic sample stamped with the end time)
        self.publisher(contract.SIM_STATUS.name).publish(self.outputs.status())
        self.log.info(f'ended: {sim.end_reason}: {sim.end_detail}')
        time.sleep(END_LINGER_S)
        return 0 if sim.success else 1


@quiet_on_stop
def main(argv: list[str] | None = None) -> int:
    """The sim_node process; a user error (unknown scenario or robot, a config value that makes no
    sense, bad parameter) is one line (a [FATAL] log line once the node exists), exit 2."""
    return report_errors('sim_node', _run, argv)


def _run(argv: list[str] | None) -> int:
    stop = StopSignals()     # the Simulator's numba compiling must not take a KeyboardInterrupt mid-callback
    ensure_local_dds()
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from .pacing import parse_waits
    from .scenario import PACING_MODES, load_scenario

    rclpy.init(args=argv if argv is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('sim_node')
    try:
        p = {k: node.declare_parameter(k, v).value for k, v in PARAMS.items()}
        try:
            sc = load_scenario(p['scenario'], duration_s=p['duration_s'] if p['duration_s'] > 0 else None,
                               seed=p['seed'] if p['seed'] >= 0 else None)
            if p['robot']:
                sc = sc.with_(robot=p['robot'])
        except user_error_types() as exc:
            node.get_logger().fatal(one_line(exc))
            return USER_ERROR_EXIT
        mode = p['pacing'] or sc.raw['pacing']
        try:
            if mode not in PACING_MODES:
                raise ValueError(f'parameter pacing: {mode!r} is not one of {PACING_MODES}. Fix: set pacing to one of them')
            if p['lockstep_on_timeout'] not in ('hold', 'abort'):
                raise ValueError("parameter lockstep_on_timeout: use 'hold' or 'abort'")
            waits = parse_waits(contract.SIM_STATUS.name, p['wait_for_subscribers'], p['wait_for'],
                                lambda t: t in contract.TOPICS_BY_NAME or _is_wrench(t))
        except ValueError as exc:
            node.get_logger().error(str(exc))
            return 2
        try:
            shell = _SimShell(node, p, sc, mode, waits, stop)     # loads the robot, checks the scenario against it
        except user_error_types() as exc:
            node.get_logger().fatal(one_line(exc))
            return USER_ERROR_EXIT
        if mode == 'realtime':
            from flap_msgs_py.realtime import apply_realtime_priority
            prio = shell.sim.settings['node']['realtime_priority']
            done = apply_realtime_priority(prio)
            (node.get_logger().warning if done.startswith('not permitted') else node.get_logger().info)(
                f'scheduling: {done}' + (' (normal priority: latency and lag grow when the CPU is short)'
                                         if done.startswith('not permitted') else ''))
        shell.wait_for_start()
        node.get_logger().info(f'scenario {sc.name}: robot {shell.sim.robot.name}, {sc.duration_s:g} s, '
                               f'seed {shell.sim.seed}, pacing {mode}')
        return shell.run()
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == '__main__':
    sys.exit(main())
