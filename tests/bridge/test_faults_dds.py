"""bridge_node as a real process over DDS (loopback) under faults: a frozen or backwards-stamped
mocap stream trips the pose timeout and never re-arms; under use_sim_time without /clock it refuses
to arm, and with /clock it fails safe on wall time once every input (the clock too) stops."""
from __future__ import annotations

import time

import pytest

from bridge_rig import Rig

pytestmark = pytest.mark.ros

SLACK_S = 0.5           # DDS delivery + scheduling on a loaded 2-core machine, on top of the timeout


@pytest.fixture
def rig(tmp_path):
    made = []

    def make(**kw):
        made.append(Rig(tmp_path, **kw))
        return made[-1]
    yield make
    for r in made:
        rc, out = r.close()
        assert rc == 0, out[-3000:]


def test_frozen_then_backwards_mocap_stamps_fail_safe_over_dds(rig):
    from flap_bridge.config import load_bridge_config
    r = rig()
    pose_timeout = load_bridge_config()['safety']['pose_timeout_s']
    r.spin_until(lambda: len(r.port.snapshot()) > 5, 20, 'frames on the pty')
    r.arm_until_ok()
    t_armed = time.monotonic()
    r.spin_until(lambda: any(t > t_armed and v == r.want_cmd for t, v in r.port.snapshot()), 5, 'commanded frame')
    k_freeze = r.k
    frozen = r.t0_ns + k_freeze * 10_000_000
    r.pose_stamp_ns = lambda k: frozen                     # the same stamped pose, still 100 Hz
    t_event = time.monotonic()
    t_fs = r.failsafe_after(t_event, 5)
    print(f'frozen mocap stamp: failsafe frame {1e3 * (t_fs - t_event):.0f} ms later')
    assert t_fs - t_event < pose_timeout + SLACK_S
    ok, why = r.call_arm()
    assert not ok and 'stale mocap pose' in why
    r.pose_stamp_ns = lambda k: frozen - (k - k_freeze) * 10_000_000    # running backwards
    r.spin_for(0.3)
    ok, why = r.call_arm()
    assert not ok and 'stale mocap pose' in why, why
    tail = [v for t, v in r.port.snapshot() if t > t_fs]
    assert tail and all(v == r.want_fs for v in tail)


def test_sim_time_without_clock_never_arms_and_fails_safe_on_wall_time(rig):
    from flap_bridge.config import load_bridge_config
    r = rig(extra_params=['use_sim_time:=true'], clock=True)
    timeout = load_bridge_config()['safety']['command_timeout_s']
    r.clock_ns = lambda k: None                            # no /clock yet: ROS time stays 0
    r.cmd_stamp_ns = r.pose_stamp_ns = lambda k: 1_000_000_000 + k * 10_000_000
    r.spin_until(lambda: len(r.port.snapshot()) > 5, 20, 'frames on the pty')
    r.spin_until(lambda: r.k > 100, 5, 'a second of inputs')
    ok, why = r.call_arm()
    assert not ok and 'sim time has not started' in why, why
    assert all(v == r.want_fs for _, v in r.port.snapshot())
    # /clock starts with the inputs' time: arms on this pty link
    r.clock_ns = r.cmd_stamp_ns
    r.arm_until_ok()
    t_armed = time.monotonic()
    r.spin_until(lambda: any(t > t_armed and v == r.want_cmd for t, v in r.port.snapshot()), 5, 'commanded frame')
    # everything stops, /clock included (ROS time stands still): wall time still trips the failsafe
    r.clock_ns = r.cmd_stamp_ns = r.pose_stamp_ns = lambda k: None
    t_event = time.monotonic()
    t_fs = r.failsafe_after(t_event, 5)
    print(f'sim time, all inputs and /clock stop: failsafe frame {1e3 * (t_fs - t_event):.0f} ms later')
    assert t_fs - t_event < timeout + SLACK_S
