"""BridgeCore: everything the bridge does, without ROS (bridge_node is a thin rclpy wrapper around it).

Time: the safety logic judges every input on two clocks (see safety.py): time.monotonic (always)
and `clock()` (default time.monotonic; bridge_node passes the ROS clock under use_sim_time), and by
the input's own source stamp, which must advance. Measured rates are wall rates (time.monotonic).
Sim time (sim_time=True) is for hardware-in-the-loop runs only: arming is then refused unless the
serial port is a pseudo-terminal (`link_is_pty`: the port, symlinks resolved, is a character
device with a Unix98 pty slave major number) and the clock has started (> 0, i.e. /clock arrives).

Inputs (any thread; `now_s` is a `clock()` reading, taken when omitted):
  on_command(values, stamp_s, now_s)  actuator joint values by name, source stamp (s); each value
                                      checked (finite, |v| <= safety.command_abs_max, motor band)
                                      and used only when its joint's stamp advanced
  on_mocap(t_ns, p_m, R, now_s)       a mocap frame (source stamp, world position m, R body->world)
  arm(now_s) / disarm(now_s)
Output: the TX loop (SerialTx) calls frame(now_s) each period: the channel map's pulses for the
merged commands when the safety logic says ARMED, the failsafe pulses otherwise, encoded with the
configured protocol. status(now_s) -> flat dict for /flap/bridge/status. The inputs only update
shared state under short locks; the TX thread takes the decision (safety.output) and encodes the
frame itself, so a trigger reaches the port within one TX period whatever the input threads do.
"""
from __future__ import annotations

import os
import stat
import threading
import time
from typing import Callable, Mapping

import numpy as np

from .channel_map import ChannelMap
from .config import load_bridge_config
from .mocap import MocapSample, PoseProcessor
from .protocols import Protocol, get_protocol
from .rates import RateMeter
from .safety import Safety, SafetyConfig
from .serial_tx import SerialTx


# Linux Unix98 pty slaves (/dev/pts/N): character devices with majors 136-143 (kernel devices.txt)
PTY_SLAVE_MAJORS = range(136, 144)


def link_is_pty(port: str) -> bool:
    """True when `port` (symlinks resolved) is a pseudo-terminal slave, i.e. a HIL / test link, not a
    USB serial adapter or UART."""
    try:
        st = os.stat(os.path.realpath(port))
    except OSError:
        return False
    return stat.S_ISCHR(st.st_mode) and os.major(st.st_rdev) in PTY_SLAVE_MAJORS


def protocol_from_config(serial_cfg: Mapping) -> Protocol:
    """The Protocol named in the `serial` section, with its header settings."""
    name = serial_cfg['protocol']
    if name == 'multiprotocol':
        return get_protocol(name, **serial_cfg['multiprotocol'])
    if name == 'crsf':
        return get_protocol(name, address=serial_cfg['crsf_address'])
    return get_protocol(name)


class BridgeCore:
    """Channel map + safety + protocol + TX loop + mocap processing. cfg: validated bridge.yaml section."""

    def __init__(self, cfg: Mapping | None = None, log: Callable[[str], None] | None = None,
                 clock: Callable[[], float] | None = None, sim_time: bool = False):
        self.cfg = cfg if cfg is not None else load_bridge_config()
        self.clock = clock or time.monotonic
        self.sim_time = bool(sim_time)
        s, m = self.cfg['serial'], self.cfg['mocap']
        self.log = log or (lambda msg: None)
        self.channel_map = ChannelMap.from_dict(self.cfg['channels'])
        self.protocol = protocol_from_config(s)
        self.safety = Safety(SafetyConfig.from_dict(self.cfg['safety']), joints=self.channel_map.joints)
        self.processor = PoseProcessor(m['dropout_s'], m['rate_filter_w_n'], m['rate_filter_zeta'])
        self.commands = RateMeter()
        self.mocap = RateMeter()
        self.values: dict[str, float] = {}
        self.rejected: dict[str, str] = {}
        self.last_us: list[float] = self.channel_map.failsafe_us()
        self.last_sample: MocapSample | None = None
        self._lock = threading.Lock()
        self._tick_lock = threading.Lock()          # clock reading + safety.output, in order
        self._last_state = self.safety.state
        self.realtime = 'off'                    # bridge_node: what apply_realtime_priority did
        self.tx = SerialTx(s['port'], self.protocol, s['tx_rate_hz'], self.frame, s['reconnect_period_s'],
                           s['max_gap_s'], on_fault=self._on_fault, log=self.log)

    # ---------------------------------------------------------------- lifecycle
    def start(self) -> 'BridgeCore':
        self.tx.start()
        return self

    def stop(self) -> None:
        self.tx.stop()

    # ---------------------------------------------------------------- inputs
    def on_command(self, values: Mapping[str, float], stamp_s: float, now_s: float | None = None) -> dict[str, str]:
        """Use the valid joint values, stamped stamp_s (source time, s); returns {name: reason} of the
        rejected ones (unknown, non-finite or huge, above the motor band, stamp not advancing). A
        motor frequency above its band is also a fault (failsafe when armed)."""
        now_s = self.clock() if now_s is None else now_s
        wall_s = time.monotonic()
        abs_max = self.safety.config.command_abs_max
        rejected, valid = {}, {}
        for name, value in values.items():
            why = self.channel_map.reject_reason(name, value, abs_max)
            if why is None:
                valid[name] = float(value)
            else:
                rejected[name] = why
                if self.channel_map.above_motor_band(name, value):
                    self.safety.on_fault(now_s, f'command refused: {why}')
        for name in self.safety.on_command(now_s, valid, stamp_s, wall_s):
            rejected[name] = f'stamp {stamp_s:.6f} s not newer than the last {name!r} (frozen or backwards); ignored'
            del valid[name]
        with self._lock:
            self.values.update(valid)
            if rejected:
                self.rejected = rejected
        if valid:
            self.commands.tick(wall_s)
        return rejected

    def on_mocap(self, t_ns: int, position_m, R, now_s: float | None = None) -> MocapSample:
        """Process one mocap frame (NaN entries = untracked) and feed the safety logic."""
        now_s = self.clock() if now_s is None else now_s
        sample = self.processor.update(t_ns, position_m, R)
        self.mocap.tick(time.monotonic())
        self.safety.on_pose(now_s, sample.position_m if sample.valid else None, sample.valid, stamp_s=t_ns * 1e-9)
        self.last_sample = sample
        return sample

    def sim_time_problem(self, now_s: float) -> str | None:
        """Why sim time forbids arming now (None: allowed, or not on sim time)."""
        if not self.sim_time:
            return None
        if not link_is_pty(self.tx.port_name):
            return (f'sim time (use_sim_time) on {self.tx.port_name}, which is not a pseudo-terminal: a real '
                    'serial link never arms on sim time. Fix: use_sim_time:=false')
        if now_s <= 0.0:
            return 'sim time has not started (ROS time 0: no /clock)'
        return None

    def arm(self, now_s: float | None = None) -> tuple[bool, str]:
        """Arm request (refused with the reason unless every input is fresh; see sim_time_problem)."""
        now_s = self.clock() if now_s is None else now_s
        problem = self.sim_time_problem(now_s)
        ok, why = (False, f'arming refused: {problem}') if problem else self.safety.arm(now_s)
        self.log(why)
        return ok, why

    def disarm(self, now_s: float | None = None, reason: str = 'disarmed by request') -> None:
        self.safety.disarm(self.clock() if now_s is None else now_s, reason)
        self.log(reason)

    # ---------------------------------------------------------------- output
    def pulses(self, now_s: float | None = None) -> list[float]:
        """Pulse widths (us) to send at now_s (a clock() reading, taken when omitted)."""
        with self._tick_lock:
            armed = self.safety.output(self.clock() if now_s is None else now_s, time.monotonic())
        if armed:
            with self._lock:
                return self.channel_map.to_us(self.values)
        return self.channel_map.failsafe_us()

    def frame(self, _tx_now_s: float | None = None) -> bytes:
        """The frame the TX loop writes now (its monotonic time is not used: safety runs on clock())."""
        us = self.pulses()
        self.last_us = us
        state = self.safety.state
        if state != self._last_state:
            self._last_state = state
            self.tx.post_log(f'bridge {state.value}: {self.safety.reason}')   # TX thread: never blocks
        return self.protocol.encode_us(us)

    def _on_fault(self, _tx_now_s: float, reason: str) -> None:
        self.safety.on_fault(self.clock(), reason)

    # ---------------------------------------------------------------- status
    def status(self, now_s: float | None = None) -> dict[str, str]:
        """Flat status; now_s: monotonic time for the measured rates."""
        now_s = time.monotonic() if now_s is None else now_s
        p = self.processor
        sample = self.last_sample
        pos = '' if sample is None else ' '.join(f'{v:.3f}' for v in np.asarray(sample.position_m))
        return {
            'state': self.safety.state.value,
            'reason': self.safety.reason,
            'ready': self.sim_time_problem(self.clock()) or self.safety.ready(self.clock()) or 'yes',
            'sim_time': str(self.sim_time),
            'protocol': self.protocol.name,
            'port': self.tx.port_name,
            'connected': str(self.tx.connected),
            'tx_rate_hz': f'{self.tx.tx.rate_hz(now_s):.1f}',
            'tx_max_gap_s': f'{self.tx.tx.max_gap_s:.4f}',
            'tx_late_ticks': str(self.tx.late_ticks),
            'tx_realtime': self.realtime,
            'command_rate_hz': f'{self.commands.rate_hz(now_s):.1f}',
            'mocap_rate_hz': f'{self.mocap.rate_hz(now_s):.1f}',
            'mocap_frames': str(p.frames),
            'mocap_invalid_frames': str(p.invalid_frames),
            'mocap_dropouts': str(p.dropouts),
            'position_m': pos,
            'serial_errors': str(self.tx.errors),
            'reconnects': str(self.tx.reconnects),
            'last_error': self.tx.last_error,
            'rejected_joints': '; '.join(f'{k}: {v}' for k, v in self.rejected.items()),
            'pulses_us': ' '.join(f'{u:.0f}' for u in self.last_us[:self.channel_map.count]),
            'geofence_min_m': ' '.join(f'{v:.9g}' for v in self.safety.config.geofence_min_m),
            'geofence_max_m': ' '.join(f'{v:.9g}' for v in self.safety.config.geofence_max_m),
        }
