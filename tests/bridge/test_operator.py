"""`flap arm`, `flap disarm`, `flap status` as real processes against bridge_node over DDS: arm is
refused (exit 1, the bridge's reason) while an input is stale, succeeds once all are fresh (the
commands then on the wire), status reports the state, disarm sends failsafe; no bridge -> exit 2."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from bridge_rig import Rig

pytestmark = pytest.mark.ros


def flap(*args, timeout_s=60):
    p = subprocess.run([sys.executable, '-m', 'flap_tools.cli', *args], capture_output=True, text=True,
                       timeout=timeout_s)
    return p.returncode, p.stdout + p.stderr


def _in_background(rig, *args):
    """Run `flap ARGS` while this process keeps publishing the inputs."""
    proc = subprocess.Popen([sys.executable, '-m', 'flap_tools.cli', *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    rig.spin_until(lambda: proc.poll() is not None, 60, f'flap {" ".join(args)}')
    return proc.returncode, proc.stdout.read()


def test_arm_disarm_status_over_dds(tmp_path):
    rc, out = flap('arm', '--timeout', '1')
    assert rc == 2 and 'not available' in out, out               # no bridge yet
    # The inputs come from this test process, which also starts each `flap` command: on a loaded
    # machine that can pause its publishing past the real 0.1 s pose timeout (a correct failsafe,
    # not what this test is about), so the timeouts here are 0.5 s.
    r = Rig(tmp_path, extra_params=['pose_timeout_s:=0.5', 'command_timeout_s:=0.5'])
    try:
        r.spin_until(lambda: len(r.port.snapshot()) > 5, 20, 'frames on the pty')
        r.pose_stamp_ns = lambda k: None                         # no mocap: arming must be refused
        r.spin_for(0.3)
        # Every attempt is refused; on a loaded machine the first may name a command that has not
        # arrived yet, so retry until the commands flow and the reason is the missing mocap pose.
        deadline = time.monotonic() + 20
        while True:
            rc, out = _in_background(r, 'arm', '--timeout', '10')
            assert rc == 1 and 'arming refused' in out, out
            if 'mocap pose' in out or time.monotonic() > deadline:
                break
            r.spin_for(0.3)
        assert 'mocap pose' in out, out
        rc, out = _in_background(r, 'status', '--timeout', '10')
        assert rc == 0 and 'state' in out and 'disarmed' in out, out
        r.pose_stamp_ns = r.cmd_stamp_ns
        deadline = time.monotonic() + 20
        while True:
            rc, out = _in_background(r, 'arm', '--timeout', '10')
            if rc == 0 or time.monotonic() > deadline:
                break
        assert rc == 0 and 'armed' in out, out
        t_armed = time.monotonic()
        r.spin_until(lambda: any(t > t_armed and v == r.want_cmd for t, v in r.port.snapshot()), 5, 'commanded frame')
        rc, out = _in_background(r, 'status', '--timeout', '10')
        assert rc == 0 and any(line.split()[:2] == ['state', 'armed'] for line in out.splitlines()), out
        rc, out = _in_background(r, 'disarm', '--timeout', '10')
        assert rc == 0, out
        t_dis = time.monotonic()
        r.failsafe_after(t_dis, 5)
    finally:
        rc, out = r.close()
    assert rc == 0, out[-3000:]
