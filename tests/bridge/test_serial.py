"""pyserial over a pseudo-terminal pair: line settings, frame rate and gaps, and every failsafe scenario
asserted on the bytes that leave the port (decoded by the stream parser on the master side)."""
from __future__ import annotations

import array
import fcntl
import os
import termios
import threading
import time

import numpy as np
import pytest

from flap_bridge.core import BridgeCore
from flap_bridge.serial_tx import open_port
from flap_bridge.protocols import get_protocol

from bridge_pty import PtyPort

TCGETS2 = 0x802C542A   # Linux ioctl: struct termios2 with the exact (custom) speeds
HOVER = {'wing_bias_left': 0.2, 'wing_bias_right': -0.1, 'rudder': 0.05, 'flap_frequency': 15.0}


def test_pty_line_settings_100000_8e2():
    """The port is opened as 100000 baud 8E2. A Linux pty keeps the custom speed and the two stop
    bits but clears PARENB (the pty driver has no parity: it moves bytes, not bits), and it emulates
    no bit timing: frames arrive as fast as they are written."""
    proto = get_protocol('multiprotocol')
    master, slave = os.openpty()
    try:
        port = open_port(os.ttyname(slave), proto)
        assert (port.baudrate, port.bytesize, port.parity, port.stopbits) == (100000, 8, 'E', 2)
        buf = array.array('I', [0] * 11)
        fcntl.ioctl(port.fileno(), TCGETS2, buf, True)
        cflag, ispeed, ospeed = buf[2], buf[9], buf[10]
        assert ospeed == 100000 and ispeed == 100000
        assert cflag & termios.CSTOPB and (cflag & termios.CSIZE) == termios.CS8
        assert not cflag & termios.PARENB      # documented pty limitation
        port.write(b'\x55\x03')
        assert os.read(master, 2) == b'\x55\x03'
        port.close()
    finally:
        os.close(master)
        os.close(slave)


class Feeder:
    """Feeds commands and mocap frames at 100 Hz from a thread; each stream can be stopped or altered."""

    def __init__(self, core: BridgeCore):
        self.core = core
        self.commands = True
        self.mocap = True
        self.position = [0.0, 0.0, 1.5]
        self.nan = False
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self):
        k = 0
        while not self._stop.is_set():
            now = time.monotonic()
            if self.commands:
                self.core.on_command(HOVER, now, now)
            if self.mocap:
                p = [float('nan')] * 3 if self.nan else list(self.position)
                R = np.full((3, 3), np.nan) if self.nan else np.eye(3)
                self.core.on_mocap(k * 10_000_000, p, R, now)
            k += 1
            self._stop.wait(0.01)

    def stop(self):
        self._stop.set()
        self._t.join(2)


@pytest.fixture
def rig(bridge_cfg):
    core = BridgeCore(bridge_cfg)
    port = PtyPort(bridge_cfg['serial']['port'], core.protocol)
    core.start()
    feeder = Feeder(core)
    yield core, port, feeder
    feeder.stop()
    core.stop()
    port.close()


def _is_failsafe(core, values):
    return values == [core.protocol.us_to_value(u) for u in core.channel_map.failsafe_us()]


def _is_command(core, values):
    return values == [core.protocol.us_to_value(u) for u in core.channel_map.to_us(HOVER)]


def test_frames_at_configured_rate_no_gap_over_70ms(rig):
    core, port, _ = rig
    time.sleep(0.3)
    start = len(port.snapshot())
    time.sleep(1.5)
    frames = port.snapshot()[start:]
    t = np.array([f[0] for f in frames])
    gaps = np.diff(t)
    rate = (len(t) - 1) / (t[-1] - t[0])
    print(f'TX over pty: {len(t)} frames, {rate:.2f} Hz, max gap {gaps.max() * 1e3:.1f} ms, '
          f'mean {gaps.mean() * 1e3:.2f} ms')
    assert abs(rate - core.cfg['serial']['tx_rate_hz']) < 2.5
    assert gaps.max() < 0.070
    assert all(_is_failsafe(core, f[1]) for f in frames)     # starts disarmed: failsafe pulses only


def _arm(core, port):
    deadline = time.monotonic() + 2
    while True:
        ok, why = core.arm()
        if ok:
            break
        assert time.monotonic() < deadline, why
        time.sleep(0.02)
    t_arm = time.monotonic()
    port.wait_frames(len(port.snapshot()) + 3)
    assert _is_command(core, port.snapshot()[-1][1]), 'armed bridge should send the commands'
    return t_arm


def _first_failsafe_after(core, port, t0_s, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for t, values in port.snapshot():
            if t >= t0_s and _is_failsafe(core, values):
                return t
        time.sleep(0.005)
    raise AssertionError('no failsafe frame left the port')


# scheduling allowance on a shared, loaded 2-core machine, on top of one TX period (typical measured
# latencies are printed: 4-18 ms after the trigger)
JITTER_S = 0.030


@pytest.mark.parametrize('scenario', ['commands_stop', 'mocap_stops', 'geofence', 'nan_pose', 'disarm'])
def test_failsafe_on_the_wire(rig, scenario):
    core, port, feeder = rig
    period = 1.0 / core.cfg['serial']['tx_rate_hz']
    safety = core.cfg['safety']
    _arm(core, port)
    t_event = time.monotonic()
    if scenario == 'commands_stop':
        feeder.commands = False
        deadline = t_event + safety['command_timeout_s']
    elif scenario == 'mocap_stops':
        feeder.mocap = False
        deadline = t_event + safety['pose_timeout_s']
    elif scenario == 'geofence':
        feeder.position = [0.0, safety['geofence_max_m'][1] + 0.5, 1.5]
        deadline = t_event + 0.010    # next mocap frame (100 Hz) carries it
    elif scenario == 'nan_pose':
        feeder.nan = True
        deadline = t_event + 0.010
    else:
        core.disarm()
        deadline = t_event
    t_fs = _first_failsafe_after(core, port, t_event)
    latency = t_fs - deadline
    print(f'{scenario}: first failsafe frame {latency * 1e3:.1f} ms after the trigger deadline '
          f'(TX period {period * 1e3:.0f} ms)')
    assert latency <= period + JITTER_S
    # failsafe is latched: inputs come back, the bytes stay failsafe until re-armed
    feeder.commands, feeder.mocap, feeder.nan, feeder.position = True, True, False, [0.0, 0.0, 1.5]
    time.sleep(0.3)
    tail = [v for t, v in port.snapshot() if t > t_fs]
    assert tail and all(_is_failsafe(core, v) for v in tail)
    assert core.safety.state.value == ('disarmed' if scenario == 'disarm' else 'failsafe')
    _arm(core, port)


def test_unplug_failsafe_then_reconnect(rig):
    core, port, feeder = rig
    _arm(core, port)
    port.unplug()                                  # writes now fail with EIO, the path disappears
    deadline = time.monotonic() + 2
    while core.safety.state.value != 'failsafe':
        assert time.monotonic() < deadline, 'serial fault did not trigger failsafe'
        time.sleep(0.01)
    assert 'serial' in core.safety.reason or 'open' in core.safety.reason
    time.sleep(0.3)
    assert not core.tx.connected and core.tx.errors >= 1
    port.frames.clear()
    port.plug()                                    # replug: a new pty behind the same path
    frames = port.wait_frames(5, timeout_s=3 * core.cfg['serial']['reconnect_period_s'] + 2)
    assert core.tx.connected and core.tx.reconnects >= 1
    assert all(_is_failsafe(core, v) for _, v in frames)   # still latched after the reconnect
    st = core.status()
    assert st['last_error'] and int(st['serial_errors']) >= 1
    _arm(core, port)


def test_status_reports_measured_rates(rig):
    core, port, feeder = rig
    time.sleep(1.2)
    st = core.status()
    assert abs(float(st['tx_rate_hz']) - 50.0) < 5
    # the feeder thread offers 100 Hz; on a loaded machine it may fall behind, never exceed
    assert 50 < float(st['mocap_rate_hz']) < 110
    assert 50 < float(st['command_rate_hz']) < 110
    assert st['state'] == 'disarmed'
