"""Serial TX loop: one RC frame every 1/tx_rate_hz seconds on a monotonic schedule, with reconnects.

A daemon thread owns the port. Each tick it calls `frame_fn(now_s)` (which asks the safety logic
and the channel map what to send: commands when armed, failsafe pulses otherwise), writes the frame,
and sleeps until the next slot of a fixed monotonic schedule (t_k = t_0 + k / rate; a slot missed by
more than one period is dropped, never bursted). A write error, a blocked write or an unplugged port
closes the port and reports the fault (`on_fault(now_s, reason)`: the bridge latches failsafe), then
the loop tries to reopen the port every reconnect_period_s; frames resume at once after a reopen (as
failsafe pulses until re-armed).
"""
from __future__ import annotations

import threading
import time
from typing import Callable

import serial

from .protocols import Protocol
from .rates import RateMeter


def open_port(port: str, protocol: Protocol, write_timeout_s: float, timeout_s: float = 0.0) -> serial.Serial:
    """Open a serial port with the protocol's line settings (e.g. 100000 baud 8E2)."""
    return serial.Serial(port, baudrate=protocol.baudrate, bytesize=protocol.bytesize, parity=protocol.parity,
                         stopbits=protocol.stopbits, timeout=timeout_s, write_timeout=write_timeout_s)


class SerialTx:
    """The TX loop. Stats: tx (RateMeter of written frames), errors, last_error, reconnects, connected,
    late_ticks (gaps between writes over max_gap_s)."""

    def __init__(self, port: str, protocol: Protocol, rate_hz: float, frame_fn: Callable[[float], bytes],
                 reconnect_period_s: float, write_timeout_s: float, max_gap_s: float,
                 on_fault: Callable[[float, str], None] | None = None, log: Callable[[str], None] | None = None):
        self.port_name = port
        self.protocol = protocol
        self.period_s = 1.0 / float(rate_hz)
        self.frame_fn = frame_fn
        self.reconnect_period_s = float(reconnect_period_s)
        self.write_timeout_s = float(write_timeout_s)
        self.max_gap_s = float(max_gap_s)
        self.on_fault = on_fault
        self.log = log or (lambda msg: None)
        self.tx = RateMeter()
        self.errors = 0
        self.reconnects = 0
        self.late_ticks = 0
        self.last_error = ''
        self.last_frame = b''
        self._port: serial.Serial | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._next_open_s = 0.0
        self._last_write_s: float | None = None

    @property
    def connected(self) -> bool:
        return self._port is not None

    def start(self) -> 'SerialTx':
        self._thread = threading.Thread(target=self._run, name='flap_bridge_tx', daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
        self._close()

    # ---------------------------------------------------------------- loop
    def _run(self) -> None:
        next_s = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if self._port is None and now >= self._next_open_s:
                self._try_open(now)
            frame = self.frame_fn(now)
            if self._port is not None:
                self._write(now, frame)
            next_s += self.period_s
            now = time.monotonic()
            if next_s < now - self.period_s:
                next_s = now                       # fell behind by a whole period: drop the slot, no burst
            self._stop.wait(max(0.0, next_s - now))

    def _try_open(self, now: float) -> None:
        try:
            self._port = open_port(self.port_name, self.protocol, self.write_timeout_s)
            if self.errors:
                self.reconnects += 1
            self.log(f'serial port {self.port_name} open ({self.protocol.name}, {self.protocol.baudrate} baud '
                     f'{self.protocol.bytesize}{self.protocol.parity}{self.protocol.stopbits})')
        except (serial.SerialException, OSError, ValueError) as exc:
            self._fault(now, f'cannot open {self.port_name}: {exc}')
            self._next_open_s = now + self.reconnect_period_s

    def _write(self, now: float, frame: bytes) -> None:
        try:
            n = self._port.write(frame)
            if n != len(frame):
                raise serial.SerialTimeoutException(f'wrote {n} of {len(frame)} bytes')
        except (serial.SerialException, OSError) as exc:
            self._close()
            self._next_open_s = now + self.reconnect_period_s
            self._fault(now, f'serial write error on {self.port_name}: {exc}')
            return
        if self._last_write_s is not None and now - self._last_write_s > self.max_gap_s:
            self.late_ticks += 1
        self._last_write_s = now
        self.last_frame = frame
        self.tx.tick(now)

    def _fault(self, now: float, reason: str) -> None:
        if reason != self.last_error:
            self.log(reason)
        self.errors += 1
        self.last_error = reason
        if self.on_fault is not None:
            self.on_fault(now, reason)

    def _close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError):
                pass
