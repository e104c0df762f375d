"""Faults that must end in failsafe (or never arm), over the real BridgeCore and a pseudo-terminal
serial link: frozen / backwards mocap stamps, a command stream missing or NaN-ing a joint, huge and
out-of-band values, sim time without /clock or on a real port, a backwards safety clock, and
configs that would command throttle while disarmed. (bridge_node over DDS: test_faults_dds.py.)"""
from __future__ import annotations

import copy
import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

from flap_bridge.config import load_bridge_config
from flap_bridge.core import BridgeCore, link_is_pty
from flap_msgs_py.config import ConfigError

from bridge_pty import PtyPort

CMD = {'wing_bias_left': 0.2, 'wing_bias_right': -0.1, 'rudder': 0.05, 'flap_frequency': 15.0}
JITTER_S = 0.030        # scheduling allowance on a loaded 2-core machine (as in test_serial.py)


class Feeder:
    """Commands and mocap frames at 100 Hz from a thread. `command(k)` -> (values, stamp_s) and
    `pose_stamp_ns(k)` may be swapped while it runs; None stops that stream."""

    def __init__(self, core: BridgeCore, clock=time.monotonic):
        self.core = core
        self.clock = clock
        self.command = lambda k: (CMD, self.clock())
        self.pose_stamp_ns = lambda k: int(self.clock() * 1e9)
        self.k = 0
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self):
        while not self._stop.is_set():
            k, self.k = self.k, self.k + 1
            if self.command is not None:
                values, stamp = self.command(k)
                self.core.on_command(values, stamp)
            if self.pose_stamp_ns is not None:
                self.core.on_mocap(self.pose_stamp_ns(k), [0.0, 0.0, 1.5], np.eye(3))
            self._stop.wait(0.01)

    def stop(self):
        self._stop.set()
        self._t.join(2)


@pytest.fixture
def rig(bridge_cfg):
    made = []

    def make(cfg=bridge_cfg, **kw):
        core = BridgeCore(cfg, **kw)
        port = PtyPort(cfg['serial']['port'], core.protocol)
        core.start()
        feeder = Feeder(core, core.clock)
        made.append((core, port, feeder))
        return core, port, feeder
    yield make
    for core, port, feeder in made:
        feeder.stop()
        core.stop()
        port.close()


def wire(core, us):
    return [core.protocol.us_to_value(u) for u in us]


def arm(core, port, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while True:
        ok, why = core.arm()
        if ok:
            break
        assert time.monotonic() < deadline, why
        time.sleep(0.02)
    port.wait_frames(len(port.snapshot()) + 3)
    assert port.snapshot()[-1][1] == wire(core, core.channel_map.to_us(CMD)), 'armed: the commands on the wire'


def first_failsafe_after(core, port, t0_s, timeout_s=2.0):
    fs = wire(core, core.channel_map.failsafe_us())
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for t, values in port.snapshot():
            if t >= t0_s and values == fs:
                return t
        time.sleep(0.005)
    raise AssertionError(f'no failsafe frame left the port (state {core.safety.state.value}: {core.safety.reason})')


def assert_failsafe_in_time(core, port, t_event, timeout_s, what):
    period = 1.0 / core.cfg['serial']['tx_rate_hz']
    t_fs = first_failsafe_after(core, port, t_event)
    print(f'{what}: failsafe frame {1e3 * (t_fs - t_event):.0f} ms after the fault ({core.safety.reason})')
    assert t_fs - t_event <= timeout_s + period + JITTER_S
    assert core.safety.state.value == 'failsafe'
    return t_fs


# ---------------------------------------------------------------- 1. mocap stamps
@pytest.mark.parametrize('mode', ['frozen', 'backwards'])
def test_frozen_or_backwards_mocap_stamps_trip_the_pose_timeout(rig, mode):
    core, port, feeder = rig()
    arm(core, port)
    k0, t0_ns = feeder.k, int(time.monotonic() * 1e9)
    t_event = time.monotonic()
    if mode == 'frozen':                    # the same stamped pose, repeated at 100 Hz
        feeder.pose_stamp_ns = lambda k: t0_ns
    else:                                   # stamps running backwards 10 ms per frame
        feeder.pose_stamp_ns = lambda k: t0_ns - (k - k0) * 10_000_000
    assert_failsafe_in_time(core, port, t_event, core.cfg['safety']['pose_timeout_s'], f'{mode} mocap stamps')
    assert 'stale mocap pose' in core.safety.reason
    assert core.processor.frames > 0 and not core.arm()[0]      # frames still arrive; never re-arms on them


# ---------------------------------------------------------------- 2. per-joint staleness
@pytest.mark.parametrize('mode', ['nan_frequency', 'rudder_only', 'huge_frequency', 'frozen_command_stamp'])
def test_a_stale_joint_trips_the_command_timeout(rig, mode):
    core, port, feeder = rig()
    arm(core, port)
    t_event = time.monotonic()
    t_frozen = core.clock()
    if mode == 'nan_frequency':             # servos valid, the motor's value NaN
        feeder.command = lambda k: ({**CMD, 'flap_frequency': math.nan}, core.clock())
    elif mode == 'huge_frequency':          # finite but beyond safety.command_abs_max: like NaN
        feeder.command = lambda k: ({**CMD, 'flap_frequency': -1e9}, core.clock())
    elif mode == 'rudder_only':
        feeder.command = lambda k: ({'rudder': 0.1}, core.clock())
    else:
        feeder.command = lambda k: (CMD, t_frozen)
    assert_failsafe_in_time(core, port, t_event, core.cfg['safety']['command_timeout_s'], mode)
    assert 'stale command' in core.safety.reason
    if mode in ('nan_frequency', 'huge_frequency'):
        assert 'flap_frequency' in core.safety.reason
    # the motor never got a throttle other than the armed command's before the failsafe
    motor = core.channel_map.specs['flap_frequency'].channel
    allowed = {wire(core, core.channel_map.to_us(CMD))[motor], wire(core, core.channel_map.failsafe_us())[motor]}
    assert {v[motor] for t, v in port.snapshot() if t >= t_event} <= allowed


# ---------------------------------------------------------------- 3. sim time and the safety clock
def test_sim_time_never_arms_before_clock_or_on_a_real_port(rig, bridge_cfg, tmp_path):
    t = [0.0]
    core, port, feeder = rig(clock=lambda: t[0], sim_time=True)
    assert link_is_pty(core.tx.port_name)
    feeder.command = lambda k: (CMD, 0.01 * k)              # stamped, fresh inputs in sim time
    feeder.pose_stamp_ns = lambda k: k * 10_000_000
    time.sleep(0.1)
    ok, why = core.arm()                                    # ROS time 0: no /clock
    assert not ok and 'sim time has not started' in why
    not_pty = tmp_path / 'ttyUSB0'
    not_pty.write_text('')                                  # any non-pty device or file stands for a real port
    real = BridgeCore(copy.deepcopy({**bridge_cfg, 'serial': {**bridge_cfg['serial'], 'port': str(not_pty)}}),
                      clock=lambda: 5.0, sim_time=True)
    ok, why = real.arm()
    assert not ok and 'not a pseudo-terminal' in why and not link_is_pty(str(not_pty))
    # /clock running: arms on the pty; then every input stops and the sim clock stands still
    t[0] = 5.0
    arm(core, port)
    feeder.command = feeder.pose_stamp_ns = None
    t_event = time.monotonic()
    assert_failsafe_in_time(core, port, t_event, core.cfg['safety']['pose_timeout_s'], 'inputs stop, sim clock stopped')


def test_safety_clock_jumping_back_trips_failsafe(rig):
    offset = [0.0]
    core, port, feeder = rig(clock=lambda: time.monotonic() + offset[0])
    arm(core, port)
    t_event = time.monotonic()
    offset[0] = -5.0                                        # inputs keep coming, stamped on the same clock
    assert_failsafe_in_time(core, port, t_event, 0.0, 'safety clock 5 s back')
    assert 'backwards' in core.safety.reason


# ---------------------------------------------------------------- 4. motor band and configs
def test_motor_out_of_band_stops_or_fails_safe_never_throttles(rig):
    core, port, feeder = rig()
    spec = core.channel_map.specs['flap_frequency']
    stop = wire(core, core.channel_map.failsafe_us())[spec.channel]
    arm(core, port)
    for f in (-5.0, spec.value_min - 0.5):                  # below the band: motor stop while armed
        feeder.command = lambda k, f=f: ({**CMD, 'flap_frequency': f}, core.clock())
        n = len(port.snapshot())
        port.wait_frames(n + 5)
        assert port.snapshot()[-1][1][spec.channel] == stop and core.safety.state.value == 'armed', f
    feeder.command = lambda k: ({**CMD, 'flap_frequency': spec.value_max + 1.0}, core.clock())
    t_event = time.monotonic()
    assert_failsafe_in_time(core, port, t_event, 0.0, 'above the band')
    assert 'above the band' in core.safety.reason
    assert all(v[spec.channel] == stop for t, v in port.snapshot() if t >= t_event)


def _write_cfg(tmp_path, edit):
    data = yaml.safe_load(open(load_bridge_config.__globals__['config_path']('bridge.yaml')).read())
    edit(data['bridge'])
    p = tmp_path / 'bad_bridge.yaml'
    p.write_text(yaml.safe_dump(data))
    return p


def _motor_failsafe_900(b):
    b['channels']['joints']['flap_frequency']['failsafe_us'] = 900.0


def _no_motor_joint(b):
    del b['channels']['joints']['flap_frequency']


@pytest.mark.parametrize('edit, key, value', [(_motor_failsafe_900, 'flap_frequency.failsafe_us', '900.0'),
                                              (_no_motor_joint, 'bridge.channels.joints', "'rudder'")])
def test_unsafe_config_refused_at_load(tmp_path, edit, key, value):
    p = _write_cfg(tmp_path, edit)
    with pytest.raises(ConfigError) as exc:
        load_bridge_config(p)
    msg = str(exc.value)
    assert str(p) in msg and key in msg and value in msg and 'Fix:' in msg and '\n' not in msg
    # bridge_node refuses to start: exit 2, the one line, no traceback
    proc = subprocess.run([sys.executable, '-m', 'flap_bridge.bridge_node', '--ros-args', '-p', f'config:={p}'],
                          capture_output=True, text=True, timeout=60)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 2, out
    assert 'Traceback' not in out and msg in out
