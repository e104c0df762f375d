"""Embedded runner: one scenario in one process, no DDS, the same topics in the same bag layout.

    from flap_tools.runner import run_scenario
    res = run_scenario('hover_open_loop', out_dir='runs/hover', seed=1)   # -> RunResult
    flap run hover_open_loop --out runs/hover [--seed N] [--duration S] [--no-progress]
    flap run hover --attitude-controller tau1 [--trajectory-controller u_t2] [--task v_circle]
             [--gain-set paper] [--wind VX,VY,VZ]      # overrides of the scenario's keys

Each step: Simulator.step(); the messages due (SimOutputs) are written to the bag at the sim time (a
flap_msgs_py.bag.BackgroundBagWriter: the MCAP writing runs in a child process);
with a controller (the scenario names controllers, or one is passed), IMU and pose samples go to
controller.on_imu_sample / on_pose_sample where it has them (ControlStack: no rclpy message built),
else to on_imu / on_pose as messages, then controller.on_tick(t) runs; whatever they return is written to the
bag, and /flap/actuators/command (JointState) is merged into the simulator's commands by name (unknown
names and NaN are rejected with a warning, the last good value kept). The bag also gets
/flap/actuators/command_merged, one JointState per tick with the joints in the contract's order
(flap_msgs_py.command_merge; a DDS bag's recorder writes the same topic). Order per step is fixed, so
a seed fixes the bag's contents.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from flap_msgs_py import contract
from flap_msgs_py.cdr.encoders import Serialized
from flap_msgs_py.cdr.encoders import encode as cdr_encode
from flap_msgs_py.cdr.encoders import joint_state as cdr_joint_state
from flap_msgs_py.command_merge import CommandMerger
from flap_msgs_py.conversions import joint_state_to_dict, stamp_to_ns
from flap_sim.scenario import Scenario, load_scenario


@dataclass
class RunResult:
    """bag_path: the bag folder (None without out_dir); end_reason / end_detail; success (end reason
    'duration'); sim_time_s; wall_time_s; steps; messages (count written); rejected_commands;
    controllers (ControlStack.describe(), 'open loop', or '' for a controller without describe)."""
    bag_path: Path | None
    end_reason: str
    end_detail: str
    success: bool
    sim_time_s: float
    wall_time_s: float
    steps: int
    messages: int = 0
    topic_counts: dict = field(default_factory=dict)
    rejected_commands: int = 0
    controllers: str = ''

    @property
    def rtf(self) -> float:
        """Real-time factor (sim time / wall time)."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float('inf')


def _write(writer, topic, msg, t_ns) -> None:
    if isinstance(msg, Serialized):
        writer.write_serialized(topic, msg.type_name, msg.data, t_ns)
    else:
        writer.write(topic, msg, t_ns)


def make_controller(scenario: Scenario, robot_source, gain_set: str | None = None):
    """The ControlStack for the scenario's task and controllers; gain_set: a named gain set of
    config/control.yaml for every node that defines it (None: control.yaml's own choice)."""
    from flap_control.params import gain_set_overrides
    from flap_control.stack import ControlStack
    check_controller_names(scenario)
    raw = scenario.raw
    return ControlStack.from_config(task=raw['task'] or 'hover', attitude_controller=raw['attitude_controller'] or None,
                                    trajectory_controller=raw['trajectory_controller'] or None,
                                    robot=str(robot_source),
                                    overrides=gain_set_overrides(gain_set) if gain_set is not None else None)


def control_metadata(controller) -> dict:
    """What a controller flies, for the run metadata: a ControlStack's task, controllers, gain sets and
    the parameters that differ from config/control.yaml's; another object's class name."""
    from flap_control.params import flatten, load_node_params
    from flap_control.stack import ControlStack
    if controller is None:
        return {'attitude_controller': '', 'trajectory_controller': '', 'controller': 'open loop'}
    if not isinstance(controller, ControlStack):
        return {'controller': f'{type(controller).__module__}.{type(controller).__qualname__}'}
    p = controller.params
    att = p['attitude_node']
    named = {'attitude_node': ('controller', 'plugin'), 'trajectory_node': ('controller',), 'reference_node': ('task',)}
    overrides, gain_sets = {}, {}
    for node, params in p.items():
        if 'gain_set' in params:
            gain_sets[node] = params['gain_set']
        base = flatten(load_node_params(node, overrides={k: params[k] for k in ('gain_set',) if k in params}))
        changed = {k: v for k, v in flatten(params).items()
                   if base.get(k) != v and k.split('.')[0] not in named.get(node, ())}
        if changed:
            overrides[node] = changed
    return {'task': p['reference_node']['task'], 'attitude_controller': att.get('plugin') or att['controller'],
            'trajectory_controller': p['trajectory_node']['controller'], 'gain_sets': gain_sets,
            'parameter_overrides': overrides or None}


def embedded_metadata(sc: Scenario, controller) -> dict:
    """Run metadata (flap_msgs_py.run_metadata) of an embedded run: the scenario as flown and the controller."""
    from flap_msgs_py.run_metadata import run_metadata
    return run_metadata('flap run', scenario=sc.raw, pacing='embedded (one process: every tick answered, no DDS)',
                        **control_metadata(controller))


def run_scenario(scenario, out_dir=None, seed: int | None = None, controller=None, progress: bool = False,
                 duration_s: float | None = None, simulator=None, log=None, overwrite: bool = False,
                 gain_set: str | None = None, bag_in_process: bool = False) -> RunResult:
    """Run a scenario (name, path, dict or Scenario) to its end. out_dir: bag folder (None: no bag);
    seed/duration_s: overrides; controller: an object with on_imu/on_pose/on_tick (default: a
    ControlStack when the scenario names controllers, else open loop); simulator: a prepared
    Simulator (then scenario/seed/duration come from it); log: callable(str) for warnings;
    overwrite: replace a bag already in out_dir (default: refuse with BagError, nothing lost);
    gain_set: a named gain set of config/control.yaml for the default ControlStack. A bag written
    with a ControlStack names its controllers in metadata.yaml custom_data 'controllers'.
    bag_in_process: write the bag with BagWriter in this process (`flap bench sim`'s comparison)
    instead of the BackgroundBagWriter."""
    from flap_sim.messages import SimOutputs
    from flap_sim.simulator import Simulator
    warn = log or (lambda s: print(s, file=sys.stderr))
    if simulator is None:
        sc = load_scenario(scenario, duration_s=duration_s, seed=seed)
        sim = Simulator(scenario=sc)
    else:
        sim, sc = simulator, simulator.scenario
    if controller is None and sc.closed_loop:
        controller = make_controller(sc, sim.robot.source, gain_set)
    outputs = SimOutputs(sim)
    writer = None
    if out_dir is not None:
        from flap_msgs_py.bag import BagWriter, background
        custom = {'controllers': controller.describe()} if hasattr(controller, 'describe') else None
        # the MCAP writing in a child process (batches through a pipe) where one can be forked
        make = background.BackgroundBagWriter if background.available() and not bag_in_process else BagWriter
        writer = make(Path(out_dir), overwrite=overwrite, custom_data=custom,
                           run_metadata=embedded_metadata(sc, controller))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sim.n_steps, unit='step', desc=sc.name, mininterval=0.5, leave=True)
    cmd_topic, imu_topic, pose_topic = contract.ACTUATOR_COMMAND.name, contract.IMU.name, contract.POSE.name
    merged_topic = contract.ACTUATOR_COMMAND_MERGED.name
    merger = CommandMerger()
    n_msgs = 0
    rejected_total = 0
    t0 = time.perf_counter()
    try:
        # CDR bytes straight to the bag; the controller gets the pose and IMU samples as rclpy messages
        # (outputs.sensor_objects), nothing else it does not read is built as one
        objects = controller is not None
        # a controller that takes the samples themselves (ControlStack) gets no rclpy messages built
        samples = objects and hasattr(controller, 'on_imu_sample') and hasattr(controller, 'on_pose_sample')
        if samples:
            objects = 'samples'
        for topic, t, msg in outputs.due(True, objects):     # the initial state (t = 0)
            if writer is not None:
                _write(writer, topic, msg, t)
        while not sim.done:
            outputs.prepare()
            sim.step()
            due = outputs.due(True, objects)
            t = sim.time_ns
            produced = []
            merged = []
            if objects:
                for topic, msg in outputs.sensor_objects:
                    if samples:
                        if topic == imu_topic:
                            produced += controller.on_imu_sample(t, *msg)
                        elif topic == pose_topic:
                            produced += controller.on_pose_sample(t, *msg)
                    elif topic == imu_topic:
                        produced += controller.on_imu(t, msg)
                    elif topic == pose_topic:
                        produced += controller.on_pose(t, msg)
                produced += controller.on_tick(t)
                for topic, msg in produced:
                    if topic == cmd_topic:
                        try:
                            values = joint_state_to_dict(msg)
                            merged += merger.add(stamp_to_ns(msg.header.stamp), values)
                            rejected = sim.set_commands(values)
                        except ValueError as exc:
                            rejected = {'<message>': str(exc)}
                        for name, why in rejected.items():
                            rejected_total += 1
                            warn(f'flap run: command rejected at t = {sim.time_s:.3f} s: {why}')
                merged += merger.flush()       # every node of the process answered this step: one per tick
            if writer is not None:
                for topic, tt, msg in due:
                    _write(writer, topic, msg, tt)
                for topic, msg in produced:
                    enc = cdr_encode(msg)            # the bytes rclpy would give, a few times faster
                    if enc is None:
                        writer.write(topic, msg, t)
                    else:
                        writer.write_serialized(topic, enc.type_name, enc.data, t)
                for stamp, names, positions in merged:
                    enc = cdr_joint_state(stamp, '', names, positions)
                    writer.write_serialized(merged_topic, enc.type_name, enc.data, t)
            n_msgs += len(due) + len(produced) + len(merged)
            if bar is not None and sim.step_count % 100 == 0:
                bar.update(100)
    finally:
        wall = time.perf_counter() - t0
        counts = {}
        if writer is not None:
            counts = writer.topic_counts()
            writer.close()
        if bar is not None:
            bar.close()
    return RunResult(Path(out_dir) if out_dir is not None else None, sim.end_reason.value if sim.end_reason else '', sim.end_detail,
                     sim.success, sim.time_s, wall, sim.step_count, n_msgs, counts, rejected_total,
                     controller.describe() if hasattr(controller, 'describe') else 'open loop')


def _wind(text: str) -> list[float]:
    """'VX,VY,VZ' (m/s, world ENU) -> [vx, vy, vz]."""
    try:
        v = [float(x) for x in text.split(',')]
    except ValueError:
        v = []
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise argparse.ArgumentTypeError(f'--wind {text!r}: expected three finite numbers VX,VY,VZ in m/s, e.g. 0.5,0,0')
    return v


def scenario_overrides(sc: Scenario, task=None, attitude_controller=None, trajectory_controller=None,
                       wind=None) -> Scenario:
    """The scenario with the command line's changes (checked again; names checked with 'did you mean')."""
    from flap_msgs_py.config import ConfigError
    from flap_msgs_py.errors import did_you_mean
    changes = {}
    for key, value, flag in (('task', task, '--task'), ('attitude_controller', attitude_controller, '--attitude-controller'),
                             ('trajectory_controller', trajectory_controller, '--trajectory-controller')):
        if value is None:
            continue
        known = _known_names(key)
        if value not in known:
            raise ConfigError(f'{flag} {value!r}: unknown {key.replace("_", " ")}{did_you_mean(value, known)}. '
                              f'Fix: use one of {sorted(known)}')
        changes[key] = value
    if wind is not None:
        changes['wind'] = dict(sc.raw['wind'], constant=list(wind))
    if not changes:
        return sc
    out = sc.with_(**changes)
    if task is not None and not out.closed_loop:
        raise ConfigError(f'--task {task!r}: scenario {sc.name!r} is open loop (no controllers). '
                          f'Fix: add --attitude-controller (and --trajectory-controller for a position task)')
    return out


def check_controller_names(sc: Scenario) -> None:
    """ConfigError naming the scenario file, its key (scenario.task, scenario.attitude_controller,
    scenario.trajectory_controller), the value and the valid names (did you mean) for a name that
    config/tasks.yaml or config/control.yaml does not know; empty names (open loop, the default) pass."""
    from flap_msgs_py.config import ConfigError
    from flap_msgs_py.errors import did_you_mean
    for key in ('task', 'attitude_controller', 'trajectory_controller'):
        value = sc.raw[key]
        if not value:
            continue
        known = _known_names(key)
        if value not in known:
            raise ConfigError(f"{sc.source or sc.name}: key 'scenario.{key}': unknown {key.replace('_', ' ')} "
                              f"{value!r}{did_you_mean(value, known)}. Fix: use one of {sorted(known)}")


def _known_names(key: str) -> list[str]:
    if key == 'task':
        from flap_control.tasks import load_tasks
        return sorted(load_tasks())
    from flap_control.params import SCHEMAS
    node = 'attitude_node' if key == 'attitude_controller' else 'trajectory_node'
    return list(SCHEMAS[node]['controller'].choices)


def main(argv: list[str] | None = None) -> int:
    """`flap run SCENARIO [--out DIR] [--seed N] [--duration S] [--task T] [--attitude-controller A]
    [--trajectory-controller U] [--gain-set G] [--robot R] [--wind VX,VY,VZ] [--no-progress]`. Exit 0 on success;
    a user error (unknown scenario, robot, controller; bad value) exits 2 with one line."""
    ap = argparse.ArgumentParser(prog='flap run', description='Run a scenario with the embedded runner (no DDS).')
    ap.add_argument('scenario', help='name in config/scenarios/ or a YAML path')
    ap.add_argument('--out', default=None, help='bag folder to write (default runs/<scenario>)')
    ap.add_argument('--seed', type=int, default=None)
    ap.add_argument('--duration', type=float, default=None, help='s')
    ap.add_argument('--task', default=None, help="task of config/tasks.yaml (instead of the scenario's)")
    ap.add_argument('--attitude-controller', default=None, help="tau1, tau2 or tau3 (instead of the scenario's)")
    ap.add_argument('--trajectory-controller', default=None, help="u_t1, u_t2 or u_t3 (instead of the scenario's)")
    ap.add_argument('--gain-set', default=None,
                    help="named gain set of config/control.yaml for every node that defines it ('paper': the base values)")
    ap.add_argument('--robot', default=None,
                    help="robot config: name in config/robots/ or a YAML path (instead of the scenario's robot)")
    ap.add_argument('--wind', type=_wind, default=None, metavar='VX,VY,VZ',
                    help="constant wind in m/s, world ENU (instead of the scenario's; its gust is kept)")
    ap.add_argument('--no-progress', action='store_true')
    ap.add_argument('--overwrite', action='store_true', help='replace a bag already in --out')
    args = ap.parse_args(argv)
    from flap_msgs_py.bag import BagError
    from flap_msgs_py.config import ConfigError, robot_file
    sc = load_scenario(args.scenario, duration_s=args.duration, seed=args.seed)
    sc = scenario_overrides(sc, args.task, args.attitude_controller, args.trajectory_controller, args.wind)
    check_controller_names(sc)             # the scenario's names a flag did not replace, before the model is built
    if args.robot is not None:
        try:
            robot_file(args.robot)
        except ConfigError as exc:
            raise ConfigError(f'--robot {args.robot!r}: {exc}') from None
        sc = sc.with_(robot=args.robot)
    try:
        robot_file(sc.raw['robot'])        # an unknown robot fails here, before the model is built
    except ConfigError as exc:
        raise ConfigError(f"{sc.source or sc.name}: key 'scenario.robot': {exc}") from None
    if sc.closed_loop:
        from flap_control.allocation import load_allocation
        load_allocation(sc.raw['robot'])   # a robot without (or with a misspelt) allocation fails here too
    if args.gain_set is not None:
        from flap_control.params import gain_set_overrides
        gain_set_overrides(args.gain_set)  # an unknown gain set fails before the run
        if not sc.closed_loop:
            raise ConfigError(f'--gain-set {args.gain_set!r}: scenario {sc.name!r} is open loop (no controllers). '
                              f'Fix: add --attitude-controller')
    out = args.out or str(Path('runs') / sc.name)
    try:
        res = run_scenario(sc, out_dir=out, progress=not args.no_progress, overwrite=args.overwrite,
                           gain_set=args.gain_set)
    except BagError as exc:
        raise BagError(f'{exc} (flap run: add --overwrite to replace it)') from None
    print(f'flap run: {sc.name}: {res.end_reason} ({res.end_detail}); sim {res.sim_time_s:.3f} s in '
          f'{res.wall_time_s:.2f} s wall (x{res.rtf:.1f}); {res.messages} messages -> {res.bag_path}')
    print(f'flap run: controllers: {res.controllers}')
    return 0 if res.success else 1


if __name__ == '__main__':
    sys.exit(main())
