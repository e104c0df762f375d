"""Simulator-side RC receiver for hardware-in-the-loop runs without hardware (no ROS here).

It plays the robot's RC receiver: it owns a pseudo-terminal pair and makes its slave reachable at a
fixed path (a symlink, e.g. /tmp/flap_hil/ttyRC) that the bridge opens as its "TX module" port; it
reads the bytes the bridge writes, finds frames with the protocol's stream parser, turns channel
values into pulse widths (the protocol's scale) and pulse widths into joint values with the inverse
channel map (ChannelMap.from_us). Like a real receiver it goes to failsafe when frames stop for
signal_loss_s (the Multiprotocol module's 70 ms): motor stop, servos neutral.
A real serial device can be read instead (device=...), e.g. a USB-serial loopback to a real module.
"""
from __future__ import annotations

import os
import select
import threading
import time
from typing import Callable

from .channel_map import ChannelMap
from .protocols import Protocol


class RcReceiver:
    """Reads RC frames; calls on_values(values: dict, failsafe: bool, now_s) per frame or on signal loss."""

    def __init__(self, protocol: Protocol, channel_map: ChannelMap, on_values: Callable[[dict, bool, float], None],
                 link: str = '', device: str = '', signal_loss_s: float = 0.07):
        self.protocol = protocol
        self.channel_map = channel_map
        self.on_values = on_values
        self.link = link
        self.device = device
        self.signal_loss_s = float(signal_loss_s)
        self.parser = protocol.parser()
        self.frames = 0
        self.signal_lost = True
        self.last_frame_s: float | None = None
        self._fd = None
        self._serial = None
        self._slave_fd = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def open(self) -> str:
        """Create the pty (and its link) or open the device; returns the path the bridge should open."""
        if self.device:
            from .serial_tx import open_port
            self._serial = open_port(self.device, self.protocol)
            self._fd = self._serial.fileno()
            return self.device
        master, slave = os.openpty()
        self._fd, self._slave_fd = master, slave       # keep the slave open: no hang-up between bridge reopens
        name = os.ttyname(slave)
        if self.link:
            os.makedirs(os.path.dirname(os.path.abspath(self.link)), exist_ok=True)
            if os.path.lexists(self.link):
                os.unlink(self.link)
            os.symlink(name, self.link)
            return self.link
        return name

    def start(self) -> 'RcReceiver':
        if self._fd is None:
            self.open()
        self._thread = threading.Thread(target=self._run, name='flap_rc_receiver', daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._serial is not None:
            self._serial.close()
        elif self._fd is not None:
            os.close(self._fd)
            os.close(self._slave_fd)
            if self.link and os.path.islink(self.link):
                os.unlink(self.link)

    def decode(self, values: list[int]) -> dict:
        """Channel values -> joint values through the protocol scale and the inverse channel map."""
        return self.channel_map.from_us([self.protocol.value_to_us(v) for v in values])

    def _run(self) -> None:
        poll_s = self.signal_loss_s / 4
        while not self._stop.is_set():
            r, _, _ = select.select([self._fd], [], [], poll_s)
            now = time.monotonic()
            if r:
                try:
                    data = os.read(self._fd, 4096)
                except OSError:
                    data = b''
                for values in self.parser.feed(data):
                    self.frames += 1
                    self.last_frame_s = now
                    self.signal_lost = False
                    self.on_values(self.decode(values), False, now)
            if (not self.signal_lost and self.last_frame_s is not None
                    and now - self.last_frame_s > self.signal_loss_s):
                self.signal_lost = True
                self.on_values(self.channel_map.neutral_values(), True, now)
