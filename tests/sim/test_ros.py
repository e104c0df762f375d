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
    proc = subprocess.run([sys.executable, '-m', 'flap_msgs_py.cli', 'launch', 'sim', 'duration_s:=0.3',
                           '--record', str(out)], cwd=repo_root, env=local_dds_env(), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    counts = open_bag(out).count()
    for topic in ('/clock', '/flap/pose', '/flap/imu', '/flap/joint_states', '/flap/aero/wrench',
                  '/flap/ground_truth/odom', '/flap/sim/status'):
        assert counts.get(topic, 0) > 0, (topic, counts)
    assert counts['/flap/imu'] > 100            # 1 kHz IMU over 0.3 s (best effort: most arrive)
