"""sim_node and the recorder as real processes over DDS, through `flap launch`."""
import subprocess
import sys

import pytest

from flap_msgs_py.bag import open_bag
from flap_msgs_py.env import local_dds_env


@pytest.mark.ros
@pytest.mark.slow
def test_sim_node_and_recorder_through_flap_launch(tmp_path, repo_root):
    out = tmp_path / 'simrun'
    proc = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'launch', 'sim', 'duration_s:=0.3',
                           '--record', str(out)], cwd=repo_root, env=local_dds_env(), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    counts = open_bag(out).count()
    for topic in ('/clock', '/flap/pose', '/flap/imu', '/flap/joint_states', '/flap/aero/wrench',
                  '/flap/ground_truth/odom', '/flap/sim/status'):
        assert counts.get(topic, 0) > 0, (topic, counts)
    assert counts['/flap/imu'] > 100            # 1 kHz IMU over 0.3 s (best effort: most arrive)


def _lockstep_run(repo_root, tmp_path, tag):
    import json
    out = tmp_path / f'bag_{tag}'
    cmds = tmp_path / f'cmds_{tag}.jsonl'
    env = local_dds_env()
    responder = subprocess.Popen([sys.executable, str(repo_root / 'tests' / 'sim' / 'responder_node.py'),
                                  '--out', str(cmds)], cwd=repo_root, env=env, start_new_session=True)
    try:
        proc = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'launch', 'sim', 'pacing:=lockstep',
                               'duration_s:=0.3', 'subscribers:=2', '--record', str(out)],
                              cwd=repo_root, env=env, capture_output=True, text=True, timeout=150)
    finally:
        try:
            responder.wait(timeout=20)
        except subprocess.TimeoutExpired:
            import os
            import signal
            os.killpg(responder.pid, signal.SIGKILL)
            responder.wait(timeout=10)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    sent = [json.loads(line) for line in cmds.read_text().splitlines()]
    recorded = [(t, list(m.name), list(m.position)) for _, t, m in
                open_bag(out).messages(['/flap/actuators/command'])]
    return sent, recorded


@pytest.mark.ros
@pytest.mark.slow
def test_two_lockstep_runs_give_identical_command_sequences(tmp_path, repo_root):
    a, rec_a = _lockstep_run(repo_root, tmp_path, 'a')
    b, rec_b = _lockstep_run(repo_root, tmp_path, 'b')
    # the simulator waits for ticks 0, 10, ..., 290 ms; the answer for 300 ms (the end) may or may not
    # be sent before the responder sees the final status, so it is left out of the comparison
    a = [c for c in a if c[0] < 300_000_000]
    b = [c for c in b if c[0] < 300_000_000]
    assert [t for t, _ in a] == [i * 10_000_000 for i in range(30)]
    assert a == b                                # same stamps, same values (computed from the sim's poses)
    freqs = {round(v['flap_frequency'], 9) for _, v in a}
    assert len(freqs) > 5                        # the commands really depend on the simulated state
