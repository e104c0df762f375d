"""Run the closed-loop ROS graph (config/graphs/closed_loop.yaml) through `flap launch` and time it.

Used by `flap bench ros`, `make demo` and the ROS-vs-embedded test. Every node is its own process
(layout per_node) or the control nodes share one (layout composed),
DDS on loopback (local_dds_env), the recorder writes the bag. The real-time factor is taken from the
bag itself: simulated time between the first and the last /clock message over the wall time between
their publication (the MCAP publish time is the publisher's wall-clock source timestamp), so the
graph's start-up and shutdown are not counted.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from flap_msgs_py.env import local_dds_env

GRAPH = 'closed_loop'


def flap_executable() -> list[str]:
    """The `flap` command of this interpreter's environment."""
    exe = Path(sys.prefix) / 'bin' / 'flap'
    if exe.exists():
        return [str(exe)]
    return [sys.executable, '-m', 'flap_tools']


def launch_command(scenario: str, out_dir: str | os.PathLike, task: str, attitude_controller: str = 'tau3',
                   trajectory_controller: str = 'u_t1', pacing: str = 'lockstep', use_rate_filter: bool = True,
                   graph: str = GRAPH, layout: str = 'per_node') -> list[str]:
    """The `flap launch` command line of the closed loop (layout: per_node | composed)."""
    return flap_executable() + [
        'launch', graph, f'scenario:={scenario}', f'pacing:={pacing}', f'task:={task}', f'layout:={layout}',
        f'attitude_controller:={attitude_controller}', f'trajectory_controller:={trajectory_controller}',
        f'use_rate_filter:={"true" if use_rate_filter else "false"}', '--record', str(out_dir)]


def clock_timing(bag_folder: str | os.PathLike) -> tuple[float, float]:
    """(simulated s, wall s) between the first and the last /clock message of a bag: the sim times the
    messages carry, and their publication times (the publisher's wall clock). Not the log times: a
    sim-time recorder stamps a whole batch with the one sim time it knows when it takes the batch."""
    import struct

    from mcap.reader import make_reader
    folder = Path(bag_folder)
    files = sorted(folder.glob('*.mcap')) if folder.is_dir() else [folder]
    if not files:
        raise FileNotFoundError(f'no .mcap in {folder}')
    first = last = None
    with files[0].open('rb') as fh:
        for _schema, _channel, msg in make_reader(fh).iter_messages(topics=['/clock']):
            if first is None:
                first = msg
            last = msg
    if first is None or last is first:
        return 0.0, 0.0

    def sim_s(m) -> float:           # rosgraph_msgs/Clock CDR: 4-byte encapsulation, int32 sec, uint32 nanosec
        sec, nsec = struct.unpack_from('<iI' if m.data[1] == 1 else '>iI', m.data, 4)
        return sec + nsec * 1e-9
    return sim_s(last) - sim_s(first), (last.publish_time - first.publish_time) * 1e-9


def write_scenario(scenario: dict, path: str | os.PathLike) -> Path:
    """Write a scenario mapping (flap_sim.scenario schema) as a `scenario:` YAML file for sim_node."""
    import yaml
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(yaml.safe_dump({'scenario': scenario}, sort_keys=False))
    return p


def run_graph(scenario, out_dir: str | os.PathLike, task: str = 'hover', attitude_controller: str = 'tau3',
              trajectory_controller: str = 'u_t1', pacing: str = 'lockstep', use_rate_filter: bool = True,
              timeout_s: float = 300.0, quiet: bool = True, layout: str = 'composed') -> dict:
    """Launch the graph until the sim node ends the run (or timeout_s, then SIGINT); returns
    {scenario, exit_code, bag, sim_time_s, wall_s, rtf, startup_s, total_wall_s, cpu_s (CPU time of
    the launcher and every node, start-up included), output}.
    scenario: a name/path for sim_node, or a mapping (written next to the bag folder first, with the
    pacing it flies: sim_node takes the graph's pacing, not the file's)."""
    out = Path(out_dir)
    if isinstance(scenario, dict):
        scenario = str(write_scenario(dict(scenario, pacing=pacing), out.parent / f'{out.name}_scenario.yaml').resolve())
    cmd = launch_command(scenario, out, task, attitude_controller, trajectory_controller, pacing, use_rate_filter,
                         layout=layout)
    env = local_dds_env()
    if not env.get('ROS_DOMAIN_ID'):
        # a graph of its own: another graph on this machine (same default domain 0) would cross-talk
        import random
        env['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 101))
    import resource
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, text=True,
                            stdout=subprocess.PIPE if quiet else None, stderr=subprocess.STDOUT if quiet else None)
    try:
        output, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            output, _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            output, _ = proc.communicate()
    total = time.monotonic() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)      # the launcher waits for its nodes: theirs too
    cpu_s = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    sim_s, wall_s = (0.0, 0.0)
    try:
        sim_s, wall_s = clock_timing(out)
    except (FileNotFoundError, OSError, ValueError):
        pass
    return {'scenario': scenario, 'domain_id': env['ROS_DOMAIN_ID'], 'exit_code': proc.returncode, 'bag': str(out), 'sim_time_s': sim_s,
            'wall_s': wall_s, 'rtf': sim_s / wall_s if wall_s > 0 else 0.0, 'startup_s': max(0.0, total - wall_s),
            'total_wall_s': total, 'cpu_s': cpu_s, 'output': output or ''}
