"""`flap launch` end to end: real node processes over Fast DDS on loopback, the recorder, real MCAP.

Each bag is decoded by mcap-ros2-support and, independently, by rosbags. Every process started
here is ended (the launcher's process group and the nodes' pids are killed in `finally`).
"""
from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
import yaml

from flap_msgs_py.bag import open_bag, recover_bag

pytestmark = pytest.mark.ros

STARTED = re.compile(r'\[flap launch\] started (\S+) \(pid (\d+)\)')


class Launch:
    """`python -m flap_tools launch ...` in its own session, its output collected line by line."""

    def __init__(self, args, cwd):
        self.proc = subprocess.Popen([sys.executable, '-m', 'flap_tools', 'launch', *map(str, args)],
                                     cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for raw in iter(self.proc.stdout.readline, b''):
            self.lines.append(raw.decode('utf-8', 'replace').rstrip('\n'))

    @property
    def output(self) -> str:
        return '\n'.join(self.lines)

    def pids(self) -> dict[str, int]:
        return {m.group(1): int(m.group(2)) for line in self.lines for m in [STARTED.search(line)] if m}

    def wait_for(self, pattern: str, timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if re.search(pattern, self.output):
                return
            if self.proc.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.05)
        raise AssertionError(f'{pattern!r} not seen in launcher output:\n{self.output}')

    def wait(self, timeout_s: float = 60.0) -> int:
        code = self.proc.wait(timeout=timeout_s)
        self._reader.join(timeout=5)
        return code

    def cleanup(self):
        for pid in self.pids().values():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait(timeout=10)


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def assert_all_gone(pids, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.05)
    assert not [p for p in pids if alive(p)], f'orphans left: {[p for p in pids if alive(p)]}'


def graph(tmp_path, nodes_yaml: str, name='g') -> Path:
    p = tmp_path / f'{name}.yaml'
    p.write_text(f'graph: {{name: {name}}}\nnodes:\n{nodes_yaml}')
    return p


def decode_both(folder: Path):
    """{topic: [msg...]} from mcap-ros2-support and from rosbags."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    mcap_file = next(folder.glob('*.mcap'))
    a: dict = {}
    with open(mcap_file, 'rb') as f:
        for _, ch, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            a.setdefault(ch.topic, []).append(msg)
    b: dict = {}
    with AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            b.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return a, b


def test_launch_records_talkers_decoded_by_two_decoders(tmp_path):
    bag = tmp_path / 'rec'
    run = Launch(['record_test', 'count:=40', 'rate_hz:=50', '--record', bag], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert "end of run: node 'pose_talker' finished" in run.output
    assert re.search(r'^\[chatter\s*\] .*published 40 messages on /chatter', run.output, re.M), run.output
    assert re.search(r'^\[recorder\s*\] .*recording /flap/pose \[geometry_msgs/msg/PoseStamped\] \(best effort\)',
                     run.output, re.M)
    assert_all_gone(run.pids().values())
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'rec.mcap']

    a, b = decode_both(bag)
    # /chatter is reliable: every message arrives. /flap/pose is best effort (sensor-data QoS, as the
    # contract says): on a loaded machine DDS may drop a sample, so each recorded pose must be one
    # that was sent, in order, and nearly all must be there.
    n_pose = len(a['/flap/pose'])
    assert 38 <= n_pose <= 40, n_pose
    for decoded in (a, b):
        assert len(decoded['/chatter']) == 40 and len(decoded['/flap/pose']) == n_pose
        assert [m.data for m in decoded['/chatter']] == [f'hello {i}' for i in range(40)]
        idx = [round(m.pose.position.x / 0.01) for m in decoded['/flap/pose']]
        assert idx == sorted(set(idx)) and 0 <= idx[0] and idx[-1] <= 39
        assert [m.pose.position.x for m in decoded['/flap/pose']] == pytest.approx([0.01 * i for i in idx])
        assert all(m.header.frame_id == 'world' for m in decoded['/flap/pose'])
        # yaw of message i is 0.01 i rad: quaternion (0, 0, sin(i*0.005), cos(i*0.005))
        for m, i in zip(decoded['/flap/pose'], idx):
            assert m.pose.orientation.z == pytest.approx(math.sin(0.005 * i))
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']}
    assert counts['/chatter'] == 40 and counts['/flap/pose'] == n_pose
    assert info['message_count'] == sum(counts.values()) == sum(len(v) for v in a.values()) == sum(len(v) for v in b.values())
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
           for t in info['topics_with_message_count']}
    assert qos['/flap/pose']['reliability'] == 'best_effort' and qos['/chatter']['reliability'] == 'reliable'


def test_crash_ends_the_graph_naming_the_node_without_orphans(tmp_path):
    g = graph(tmp_path, """\
  - {name: forever, package: flap_msgs_py, executable: talker, parameters: [{count: 0, rate_hz: 20.0}]}
  - {name: crasher, package: flap_msgs_py, executable: talker,
     parameters: [{topic: /other, count: 5, rate_hz: 10.0, exit_code: 3}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 3, run.output
    assert "node 'crasher' crashed (exit code 3)" in run.output
    pids = run.pids()
    assert set(pids) == {'recorder', 'forever', 'crasher'}
    assert_all_gone(pids.values())
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()     # the recorder was stopped cleanly
    assert open_bag(tmp_path / 'bag').complete


def test_sigint_stops_every_node_and_leaves_a_complete_bag(tmp_path):
    g = graph(tmp_path, """\
  - {name: forever, package: flap_msgs_py, executable: talker, parameters: [{count: 0, rate_hz: 50.0}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        run.wait_for(r'recording /chatter')
        time.sleep(1.0)
        run.proc.send_signal(signal.SIGINT)
        code = run.wait(60)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert 'SIGINT received: stopping the graph' in run.output
    assert_all_gone(run.pids().values())
    reader = open_bag(tmp_path / 'bag')
    assert reader.complete
    info = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    n = reader.count()['/chatter']
    assert n >= 20 and info['message_count'] == sum(reader.count().values())
    data = [m.data for _, _, m in reader.messages('/chatter')]
    first = int(data[0].split()[1])
    assert data == [f'hello {i}' for i in range(first, first + n)]   # no gap


def test_kill9_of_the_recorder_loses_about_a_second_at_most(tmp_path):
    rate_hz = 100.0
    g = graph(tmp_path, f"""\
  - {{name: forever, package: flap_msgs_py, executable: talker, parameters: [{{count: 0, rate_hz: {rate_hz}}}]}}
""")
    bag = tmp_path / 'bag'
    run = Launch([g, '--record', bag], cwd=tmp_path)
    try:
        run.wait_for(r'recording /chatter')
        time.sleep(3.0)
        kill_ns = time.time_ns()
        os.kill(run.pids()['recorder'], signal.SIGKILL)
        code = run.wait(60)
    finally:
        run.cleanup()
    assert code == 128 + signal.SIGKILL, run.output
    assert "node 'recorder' crashed (killed by SIGKILL)" in run.output
    assert_all_gone(run.pids().values())
    assert not (bag / 'metadata.yaml').exists()
    reader = open_bag(bag)
    assert not reader.complete
    msgs = [(t, m.data) for _, t, m in reader.messages('/chatter')]
    assert reader.truncated or not reader.complete
    n = len(msgs)
    first = int(msgs[0][1].split()[1])
    assert [d for _, d in msgs] == [f'hello {i}' for i in range(first, first + n)]   # a clean prefix
    lost_s = (kill_ns - msgs[-1][0]) / 1e9
    print(f'kill -9: {n} messages survived; the last one {lost_s:.2f} s before the kill')
    assert lost_s < 1.5, f'lost {lost_s:.2f} s of data'   # chunk_period_s 0.5 s + flush timer + load
    assert n >= 100                       # ~300 published while it recorded
    # recover_bag makes it a complete bag that rosbags reads
    recover_bag(bag)
    a, b = decode_both(bag)
    assert len(a['/chatter']) == len(b['/chatter']) == n


def test_recorder_stopping_alone_ends_the_graph_non_zero(tmp_path):
    """SIGINT to the recorder alone: it closes its bag (exit 0), and the graph must not run on unrecorded."""
    g = graph(tmp_path, """\
  - {name: forever, package: flap_msgs_py, executable: talker, parameters: [{count: 0, rate_hz: 50.0}]}
""")
    bag = tmp_path / 'bag'
    run = Launch([g, '--record', bag], cwd=tmp_path)
    try:
        run.wait_for(r'recording /chatter')
        time.sleep(1.0)
        os.kill(run.pids()['recorder'], signal.SIGINT)
        code = run.wait(60)
    finally:
        run.cleanup()
    assert code == 1, run.output
    said = [line for line in run.lines if "required node 'recorder' ended" in line]
    assert len(said) == 1 and 'stopping the graph (exit 1)' in said[0], run.output
    assert_all_gone(run.pids().values())
    reader = open_bag(bag)
    assert reader.complete and reader.count()['/chatter'] >= 20


def test_a_node_marked_required_ending_with_0_ends_the_graph(tmp_path):
    g = graph(tmp_path, """\
  - {name: forever, package: flap_msgs_py, executable: talker, parameters: [{count: 0, rate_hz: 20.0}]}
  - {name: short, package: flap_msgs_py, executable: talker, required: true,
     parameters: [{topic: /other, count: 5, rate_hz: 20.0}]}
""")
    run = Launch([g, '--no-record'], cwd=tmp_path)
    try:
        code = run.wait(60)
    finally:
        run.cleanup()
    assert code == 1, run.output
    assert "required node 'short' ended (exit code 0) while the graph ran" in run.output
    assert "node 'short' finished" not in run.output
    assert_all_gone(run.pids().values())


@pytest.mark.parametrize('layout,crashed', [('per_node', 'attitude_node'), ('composed', 'control_node')])
def test_a_bad_controller_stops_the_closed_loop_in_one_line_without_tracebacks(tmp_path, layout, crashed):
    """The other nodes are stopped by SIGINT wherever they are in their start-up: quietly."""
    run = Launch(['closed_loop', 'attitude_controller:=tau9', f'layout:={layout}', '--no-record'], cwd=tmp_path)
    try:
        code = run.wait(120)
    finally:
        run.cleanup()
    assert code == 2, run.output
    assert 'Traceback' not in run.output and 'KeyboardInterrupt' not in run.output, run.output
    fatal = [line for line in run.lines if '[FATAL]' in line]
    assert len(fatal) == 1 and "got 'tau9'" in fatal[0] and "['tau1', 'tau2', 'tau3']" in fatal[0], run.output
    assert f"node '{crashed}' crashed (exit code 2)" in run.output
    assert 'while stopping' not in run.output, run.output       # every other node ended with exit 0
    assert_all_gone(run.pids().values())


@pytest.mark.slow
def test_kill9_of_the_launcher_takes_the_nodes_with_it(tmp_path):
    g = graph(tmp_path, """\
  - {name: forever, package: flap_msgs_py, executable: talker, parameters: [{count: 0, rate_hz: 20.0}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        run.wait_for(r'recording /chatter')
        pids = run.pids()
        os.kill(run.proc.pid, signal.SIGKILL)
        run.wait(30)
        assert_all_gone(pids.values(), timeout_s=20.0)
    finally:
        run.cleanup()
    # PR_SET_PDEATHSIG delivered SIGTERM: the recorder closed its bag
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not (tmp_path / 'bag' / 'metadata.yaml').exists():
        time.sleep(0.1)
    assert open_bag(tmp_path / 'bag').complete


def test_recorder_include_exclude_and_own_recorder_entry(tmp_path):
    g = graph(tmp_path, """\
  - {name: rec, package: flap_msgs_py, executable: recorder_node,
     parameters: [{exclude_regex: '^/(skip|rosout|parameter_events)$'}]}
  - {name: keep, package: flap_msgs_py, executable: talker, end_of_run: true,
     parameters: [{topic: /keep, count: 20, rate_hz: 50.0, wait_for_subscribers: 1}]}
  - {name: skip, package: flap_msgs_py, executable: talker, parameters: [{topic: /skip, count: 0, rate_hz: 50.0}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert set(run.pids()) == {'rec', 'keep', 'skip'}       # the graph's own recorder, no second one
    reader = open_bag(tmp_path / 'bag')
    assert reader.topics() == {'/keep': 'std_msgs/msg/String'}
    assert reader.count() == {'/keep': 20}


def test_bad_recorder_parameter_is_named(tmp_path):
    g = graph(tmp_path, """\
  - {name: rec, package: flap_msgs_py, executable: recorder_node, parameters: [{queue_depth: 0}]}
  - {name: t, package: flap_msgs_py, executable: talker, parameters: [{count: 0}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 2, run.output
    assert "key 'queue_depth': value 0 is out of range [1, 100000]" in run.output
    assert "node 'rec' crashed (exit code 2)" in run.output
    assert_all_gone(run.pids().values())


STUBBORN = '''#!{python}
"""A node-like process that ignores SIGINT and SIGTERM and starts a child of its own."""
import signal, subprocess, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(600)'])
print('grandchild', child.pid, flush=True)
time.sleep(600)
'''


@pytest.mark.slow
def test_stubborn_node_and_its_children_are_killed(tmp_path, monkeypatch):
    """SIGINT -> SIGTERM -> SIGKILL escalation, and the node's own children go with its process group."""
    prefix = tmp_path / 'prefix'
    exe = prefix / 'lib' / 'stubborn_pkg' / 'stubborn'
    exe.parent.mkdir(parents=True)
    exe.write_text(STUBBORN.format(python=sys.executable))
    exe.chmod(0o755)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    g = graph(tmp_path, """\
  - {name: stubborn, package: stubborn_pkg, executable: stubborn}
  - {name: short, package: flap_msgs_py, executable: talker, end_of_run: true, parameters: [{count: 10, rate_hz: 10.0}]}
""")
    run = Launch([g, '--no-record', '--sigint-timeout-s', '0.5', '--sigterm-timeout-s', '0.5'], cwd=tmp_path)
    try:
        run.wait_for(r'grandchild (\d+)')
        grandchild = int(re.search(r'grandchild (\d+)', run.output).group(1))
        code = run.wait(60)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert "end of run: node 'short' finished" in run.output
    assert 'stubborn still running: sending SIGTERM' in run.output
    assert 'stubborn still running: sending SIGKILL' in run.output
    assert_all_gone(list(run.pids().values()) + [grandchild])


@pytest.mark.slow
def test_recorder_follows_a_best_effort_publisher_that_appears_later(tmp_path):
    g = graph(tmp_path, """\
  - {name: rel, package: flap_msgs_py, executable: talker,
     parameters: [{topic: /mixed, prefix: rel, qos: reliable, count: 0, rate_hz: 20.0}]}
  - {name: be, package: flap_msgs_py, executable: talker, end_of_run: true,
     parameters: [{topic: /mixed, prefix: be, qos: sensor, count: 30, rate_hz: 20.0, start_delay_s: 1.5,
                   wait_for_subscribers: 1}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert 'recording /mixed [std_msgs/msg/String] (reliable)' in run.output
    assert '/mixed: a best-effort publisher appeared; resubscribing best effort' in run.output
    data = [m.data for _, _, m in open_bag(tmp_path / 'bag').messages('/mixed')]
    be = [d for d in data if d.startswith('be ')]
    assert len(be) >= 25, data          # best effort on loopback: nearly all arrive
    assert any(d.startswith('rel ') for d in data)


@pytest.mark.slow
def test_recorder_logs_simulation_time_under_use_sim_time(tmp_path):
    """With use_sim_time the log time is the /clock time at receipt (the embedded runner's time base)."""
    from mcap.reader import make_reader
    g = tmp_path / 'sim.yaml'
    g.write_text("""\
graph: {name: simtime, use_sim_time: true}
nodes:
  - {name: clock, package: flap_msgs_py, executable: talker, use_sim_time: false,
     parameters: [{topic: /clock, type: clock, qos: clock, count: 0, rate_hz: 100.0, clock_start_s: 1.0}]}
  - {name: chatter, package: flap_msgs_py, executable: talker, end_of_run: true,
     parameters: [{count: 30, rate_hz: 20.0, start_delay_s: 1.5, wait_for_subscribers: 1}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert '-p use_sim_time:=true' in run.output       # the recorder and chatter run on sim time
    wall_start_ns = int((tmp_path / 'sim.yaml').stat().st_mtime * 1e9)
    with open(tmp_path / 'bag' / 'bag.mcap', 'rb') as f:
        chatter = [(m.log_time, m.publish_time) for _, ch, m in make_reader(f).iter_messages(log_time_order=False)
                   if ch.topic == '/chatter']
    assert len(chatter) == 30
    sim = [t for t, _ in chatter if t >= 1_000_000_000]
    assert all(t == 0 for t, _ in chatter if t < 1_000_000_000)    # before the first /clock: 0
    assert len(sim) >= 27
    assert max(sim) < 1_000_000_000 + 60 * 10**9                  # sim time since 1 s, not wall time
    assert sim == sorted(sim)
    assert all(p >= wall_start_ns for _, p in chatter)               # publish time: the wall-clock source stamp


def test_discovery_runs_on_wall_time_before_any_clock(tmp_path):
    """use_sim_time with no /clock yet: the recorder still discovers a topic that appears later."""
    g = tmp_path / 'noclock.yaml'
    g.write_text("""\
graph: {name: noclock, use_sim_time: true}
nodes:
  - {name: late, package: flap_msgs_py, executable: talker, end_of_run: true,
     parameters: [{topic: /late, count: 20, rate_hz: 50.0, start_delay_s: 1.0, wait_for_subscribers: 1}]}
""")
    run = Launch([g, '--record', tmp_path / 'bag'], cwd=tmp_path)
    try:
        code = run.wait(90)
    finally:
        run.cleanup()
    assert code == 0, run.output
    assert 'recording /late [std_msgs/msg/String]' in run.output
    reader = open_bag(tmp_path / 'bag')
    assert reader.count()['/late'] == 20
    assert {t for _, t, _ in reader.messages('/late')} == {0}      # no /clock: simulation time 0
