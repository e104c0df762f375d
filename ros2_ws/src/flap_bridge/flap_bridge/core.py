"""BridgeCore: everything the bridge does, without ROS (bridge_node is a thin rclpy wrapper around it).

Time: the safety logic (staleness, arming) runs on `clock()` (default time.monotonic; bridge_node
passes the ROS clock under use_sim_time, so a simulator slower than real time in hardware-in-the-loop
runs is judged in its own time); measured rates are wall rates (time.monotonic).

Inputs (any thread; `now_s` is a `clock()` reading, taken when omitted):
  on_command(values, now_s)           actuator joint values by name (merged with the last ones)
  on_mocap(t_ns, p_m, R, now_s)       a mocap frame (source stamp, world position m, R body->world)
  arm(now_s) / disarm(now_s)
Output: the TX loop (SerialTx) calls frame(now_s) each period: the channel map's pulses for the
merged commands when the safety logic says ARMED, the failsafe pulses otherwise, encoded with the
configured protocol. status(now_s) -> flat dict for /flap/bridge/status. The inputs only update
shared state under short locks; the TX thread takes the decision (safety.output) and encodes the
frame itself, so a trigger reaches the port within one TX period whatever the input threads do.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Mapping

import numpy as np

from flap_msgs_py.conversions import merge_joint_values

from .channel_map import ChannelMap
from .config import load_bridge_config
from .mocap import MocapSample, PoseProcessor
from .protocols import Protocol, get_protocol
from .rates import RateMeter
from .safety import Safety, SafetyConfig
from .serial_tx import SerialTx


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
                 clock: Callable[[], float] | None = None):
        self.cfg = cfg if cfg is not None else load_bridge_config()
        self.clock = clock or time.monotonic
        s, m = self.cfg['serial'], self.cfg['mocap']
        self.log = log or (lambda msg: None)
        self.channel_map = ChannelMap.from_dict(self.cfg['channels'])
        self.protocol = protocol_from_config(s)
        self.safety = Safety(SafetyConfig.from_dict(self.cfg['safety']))
        self.processor = PoseProcessor(m['dropout_s'], m['rate_filter_w_n'], m['rate_filter_zeta'])
        self.commands = RateMeter()
        self.mocap = RateMeter()
        self.values: dict[str, float] = {}
        self.rejected: dict[str, str] = {}
        self.last_us: list[float] = self.channel_map.failsafe_us()
        self.last_sample: MocapSample | None = None
        self._lock = threading.Lock()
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
    def on_command(self, values: Mapping[str, float], now_s: float | None = None) -> dict[str, str]:
        """Merge joint values by name; returns {name: reason} of rejected entries (unknown / non-finite)."""
        now_s = self.clock() if now_s is None else now_s
        with self._lock:
            self.values, rejected = merge_joint_values(self.values, values, allowed=self.channel_map.joints)
            if rejected:
                self.rejected = rejected
        if len(rejected) < len(values):
            self.safety.on_command(now_s)
            self.commands.tick(time.monotonic())
        return rejected

    def on_mocap(self, t_ns: int, position_m, R, now_s: float | None = None) -> MocapSample:
        """Process one mocap frame (NaN entries = untracked) and feed the safety logic."""
        now_s = self.clock() if now_s is None else now_s
        sample = self.processor.update(t_ns, position_m, R)
        self.mocap.tick(time.monotonic())
        self.safety.on_pose(now_s, sample.position_m if sample.valid else None, sample.valid)
        self.last_sample = sample
        return sample

    def arm(self, now_s: float | None = None) -> tuple[bool, str]:
        ok, why = self.safety.arm(self.clock() if now_s is None else now_s)
        self.log(why)
        return ok, why

    def disarm(self, now_s: float | None = None, reason: str = 'disarmed by request') -> None:
        self.safety.disarm(self.clock() if now_s is None else now_s, reason)
        self.log(reason)

    # ---------------------------------------------------------------- output
    def pulses(self, now_s: float | None = None) -> list[float]:
        """Pulse widths (us) to send at now_s (a clock() reading)."""
        if self.safety.output(self.clock() if now_s is None else now_s):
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
        }
