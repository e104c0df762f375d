"""Embedded runner: one scenario in one process, no DDS, the same topics in the same bag layout.

    from flap_tools.runner import run_scenario
    res = run_scenario('hover_open_loop', out_dir='runs/hover', seed=1)   # -> RunResult
    flap run hover_open_loop --out runs/hover [--seed N] [--duration S] [--no-progress]

Each step: Simulator.step(); the messages due (SimOutputs) are written to the bag at the sim time;
with a controller (the scenario names controllers, or one is passed), IMU and pose samples go to
controller.on_imu / on_pose, then controller.on_tick(t) runs; whatever they return is written to the
bag, and /flap/actuators/command (JointState) is merged into the simulator's commands by name (unknown
names and NaN are rejected with a warning, the last good value kept). Order per step is fixed, so a
seed fixes the bag's contents.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from flap_msgs_py import contract
from flap_msgs_py.conversions import joint_state_to_dict

from flap_msgs_py.cdr.encoders import Serialized
from flap_msgs_py.cdr.encoders import encode as cdr_encode
from flap_sim.scenario import Scenario, load_scenario


@dataclass
class RunResult:
    """bag_path: the bag folder (None without out_dir); end_reason / end_detail; success (end reason
    'duration'); sim_time_s; wall_time_s; steps; messages (count written); rejected_commands."""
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

    @property
    def rtf(self) -> float:
        """Real-time factor (sim time / wall time)."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float('inf')


def _write(writer, topic, msg, t_ns) -> None:
    if isinstance(msg, Serialized):
        writer.write_serialized(topic, msg.type_name, msg.data, t_ns)
    else:
        writer.write(topic, msg, t_ns)


def make_controller(scenario: Scenario, robot_source):
    """The control engineer's ControlStack for the scenario's task and controllers."""
    from flap_control.stack import ControlStack
    raw = scenario.raw
    return ControlStack.from_config(task=raw['task'] or 'hover', attitude_controller=raw['attitude_controller'] or None,
                                    trajectory_controller=raw['trajectory_controller'] or None,
                                    robot=str(robot_source))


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
                 duration_s: float | None = None, simulator=None, log=None, overwrite: bool = False) -> RunResult:
    """Run a scenario (name, path, dict or Scenario) to its end. out_dir: bag folder (None: no bag);
    seed/duration_s: overrides; controller: an object with on_imu/on_pose/on_tick (default: a
    ControlStack when the scenario names controllers, else open loop); simulator: a prepared
    Simulator (then scenario/seed/duration come from it); log: callable(str) for warnings;
    overwrite: replace a bag already in out_dir (default: refuse with BagError, nothing lost)."""
    from flap_sim.messages import SimOutputs
    from flap_sim.simulator import Simulator
    warn = log or (lambda s: print(s, file=sys.stderr))
    if simulator is None:
        sc = load_scenario(scenario, duration_s=duration_s, seed=seed)
        sim = Simulator(scenario=sc)
    else:
        sim, sc = simulator, simulator.scenario
    if controller is None and sc.closed_loop:
        controller = make_controller(sc, sim.robot.source)
    outputs = SimOutputs(sim)
    writer = None
    if out_dir is not None:
        from flap_msgs_py.bag import BagWriter
        writer = BagWriter(Path(out_dir), overwrite=overwrite, run_metadata=embedded_metadata(sc, controller))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sim.n_steps, unit='step', desc=sc.name, mininterval=0.5, leave=True)
    cmd_topic, imu_topic, pose_topic = contract.ACTUATOR_COMMAND.name, contract.IMU.name, contract.POSE.name
    n_msgs = 0
    rejected_total = 0
    t0 = time.perf_counter()
    try:
        # CDR bytes straight to the bag; the controller gets the pose and IMU samples as rclpy messages
        # (outputs.sensor_objects), nothing else it does not read is built as one
        objects = controller is not None
        for topic, t, msg in outputs.due(True, objects):     # the initial state (t = 0)
            if writer is not None:
                _write(writer, topic, msg, t)
        while not sim.done:
            outputs.prepare()
            sim.step()
            due = outputs.due(True, objects)
            t = sim.time_ns
            produced = []
            if objects:
                for topic, msg in outputs.sensor_objects:
                    if topic == imu_topic:
                        produced += controller.on_imu(t, msg)
                    elif topic == pose_topic:
                        produced += controller.on_pose(t, msg)
                produced += controller.on_tick(t)
                for topic, msg in produced:
                    if topic == cmd_topic:
                        try:
                            rejected = sim.set_commands(joint_state_to_dict(msg))
                        except ValueError as exc:
                            rejected = {'<message>': str(exc)}
                        for name, why in rejected.items():
                            rejected_total += 1
                            warn(f'flap run: command rejected at t = {sim.time_s:.3f} s: {why}')
            if writer is not None:
                for topic, tt, msg in due:
                    _write(writer, topic, msg, tt)
                for topic, msg in produced:
                    enc = cdr_encode(msg)            # the bytes rclpy would give, a few times faster
                    if enc is None:
                        writer.write(topic, msg, t)
                    else:
                        writer.write_serialized(topic, enc.type_name, enc.data, t)
            n_msgs += len(due) + len(produced)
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
                     sim.success, sim.time_s, wall, sim.step_count, n_msgs, counts, rejected_total)


def main(argv: list[str] | None = None) -> int:
    """`flap run SCENARIO [--out DIR] [--seed N] [--duration S] [--no-progress]`. Exit 0 on success."""
    ap = argparse.ArgumentParser(prog='flap run', description='Run a scenario with the embedded runner (no DDS).')
    ap.add_argument('scenario', help='name in config/scenarios/ or a YAML path')
    ap.add_argument('--out', default=None, help='bag folder to write (default runs/<scenario>)')
    ap.add_argument('--seed', type=int, default=None)
    ap.add_argument('--duration', type=float, default=None, help='s')
    ap.add_argument('--no-progress', action='store_true')
    ap.add_argument('--overwrite', action='store_true', help='replace a bag already in --out')
    args = ap.parse_args(argv)
    from flap_msgs_py.bag import BagError
    from flap_msgs_py.config import ConfigError
    try:
        sc = load_scenario(args.scenario, duration_s=args.duration, seed=args.seed)
    except ConfigError as exc:
        print(f'flap run: {exc}', file=sys.stderr)
        return 2
    out = args.out or str(Path('runs') / sc.name)
    try:
        res = run_scenario(sc, out_dir=out, progress=not args.no_progress, overwrite=args.overwrite)
    except BagError as exc:
        print(f'flap run: {exc} (flap run: add --overwrite to replace it)', file=sys.stderr)
        return 2
    print(f'flap run: {sc.name}: {res.end_reason} ({res.end_detail}); sim {res.sim_time_s:.3f} s in '
          f'{res.wall_time_s:.2f} s wall (x{res.rtf:.1f}); {res.messages} messages -> {res.bag_path}')
    return 0 if res.success else 1


if __name__ == '__main__':
    sys.exit(main())
