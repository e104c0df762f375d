"""Serial TX loop: one RC frame every 1/tx_rate_hz seconds on a monotonic schedule, with reconnects.

A daemon thread owns the port. Each tick it calls `frame_fn(now_s)` (which asks the safety logic
and the channel map what to send: commands when armed, failsafe pulses otherwise), writes the frame,
and sleeps until the next slot of a fixed monotonic schedule (t_k = t_0 + k / rate, absolute
deadlines: no drift from the time a tick takes; a slot missed by more than one period is dropped,
never bursted). Writes are non-blocking (a frame that does not fit the OS output buffer at once is a
fault: the link is blocked; a timed blocking write would also fail spuriously whenever the thread is
descheduled mid-write). A write error, a blocked line or an unplugged port closes the port and
reports the fault (`on_fault(now_s, reason)`: the bridge latches failsafe), then the loop tries to
reopen the port every reconnect_period_s; frames resume at once after a reopen (as failsafe pulses
until re-armed).

The TX thread does no other I/O: its log lines go through a queue to a log thread of their own
(`LogQueue`), so a slow log sink (a full stdout pipe, the ROS logger) cannot hold a frame back.
The gap statistics (`tx.max_gap_s`, `late_ticks`) are taken when a write has returned, i.e. when
the bytes are in the port's output buffer. Python threads share one interpreter lock: whatever else
runs in the process must leave it to this thread within a few ms (bridge_node: see there).
"""
from __future__ import annotations

import os
import queue
import termios
import threading
import time
from typing import Callable

import serial

from .protocols import Protocol
from .rates import RateMeter


PORT_ERRORS = (serial.SerialException, OSError, ValueError, termios.error)


def reset_custom_speed(port: str) -> None:
    """Put a port left at a custom speed (Linux BOTHER, e.g. 100000 baud from a previous open) back to
    a standard speed. pyserial's open reads the current termios and writes it back, and the C
    library rejects the BOTHER speed code with EINVAL, so a port cannot be reopened without this."""
    fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        attrs = termios.tcgetattr(fd)
        attrs[2] = (attrs[2] & ~termios.CBAUD) | termios.B9600
        attrs[4] = attrs[5] = termios.B9600
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
    finally:
        os.close(fd)


def open_port(port: str, protocol: Protocol, write_timeout_s: float | None = 0.0, timeout_s: float = 0.0) -> serial.Serial:
    """Open a serial port with the protocol's line settings (e.g. 100000 baud 8E2); writes
    non-blocking by default (write_timeout_s 0). A port left at a custom speed is reset first."""
    def _open():
        return serial.Serial(port, baudrate=protocol.baudrate, bytesize=protocol.bytesize, parity=protocol.parity,
                             stopbits=protocol.stopbits, timeout=timeout_s, write_timeout=write_timeout_s)
    try:
        return _open()
    except termios.error:
        reset_custom_speed(port)
        return _open()


class LogQueue:
    """Log lines handed over without blocking (`put`, from the TX thread) and written by a daemon
    thread of their own (`sink(msg)`), so the TX loop never waits on a log sink."""

    def __init__(self, sink: Callable[[str], None] | None):
        self.sink = sink or (lambda msg: None)
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        self._thread: threading.Thread | None = None

    def put(self, msg: str) -> None:
        self._q.put(msg)

    def start(self) -> 'LogQueue':
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name='flap_bridge_log', daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout_s: float = 1.0) -> None:
        """Write what is queued, then end the thread."""
        if self._thread is not None:
            self._q.put(None)
            self._thread.join(timeout_s)
            self._thread = None

    def _run(self) -> None:
        while True:
            msg = self._q.get()
            if msg is None:
                return
            try:
                self.sink(msg)
            except Exception:  # noqa: BLE001 - a broken sink must not end the logging
                pass


class SerialTx:
    """The TX loop. Stats: tx (RateMeter of written frames, times taken after each write), errors,
    last_error, reconnects, connected, late_ticks (gaps between writes over max_gap_s, each logged).
    `log` is called from a log thread (LogQueue), never from the TX thread; `post_log(msg)` queues a
    line for it from any thread."""

    def __init__(self, port: str, protocol: Protocol, rate_hz: float, frame_fn: Callable[[float], bytes],
                 reconnect_period_s: float, max_gap_s: float,
                 on_fault: Callable[[float, str], None] | None = None, log: Callable[[str], None] | None = None):
        self.port_name = port
        self.protocol = protocol
        self.period_s = 1.0 / float(rate_hz)
        self.frame_fn = frame_fn
        self.reconnect_period_s = float(reconnect_period_s)
        self.max_gap_s = float(max_gap_s)
        self.on_fault = on_fault
        self._log = LogQueue(log)
        self.post_log = self._log.put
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
        self._log.start()
        self._thread = threading.Thread(target=self._run, name='flap_bridge_tx', daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
        self._close()
        self._log.stop()

    # ---------------------------------------------------------------- loop
    def _run(self) -> None:
        next_s = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            try:
                if self._port is None and now >= self._next_open_s:
                    self._try_open(now)
                frame = self.frame_fn(now)
                if self._port is not None:
                    self._write(now, frame)
            except Exception as exc:  # noqa: BLE001 - the TX thread must never die: fault, then go on
                self._close()
                self._next_open_s = now + self.reconnect_period_s
                self._fault(now, f'TX loop error: {type(exc).__name__}: {exc}')
            next_s += self.period_s
            now = time.monotonic()
            if next_s < now - self.period_s:
                next_s = now                       # fell behind by a whole period: drop the slot, no burst
            self._stop.wait(max(0.0, next_s - now))

    def _try_open(self, now: float) -> None:
        try:
            self._port = open_port(self.port_name, self.protocol)
            if self.errors:
                self.reconnects += 1
            self.post_log(f'serial port {self.port_name} open ({self.protocol.name}, {self.protocol.baudrate} baud '
                          f'{self.protocol.bytesize}{self.protocol.parity}{self.protocol.stopbits})')
        except PORT_ERRORS as exc:
            self._fault(now, f'cannot open {self.port_name}: {exc}')
            self._next_open_s = now + self.reconnect_period_s

    def _write(self, now: float, frame: bytes) -> None:
        try:
            n = self._port.write(frame)
            if n != len(frame):
                raise serial.SerialTimeoutException(f'output blocked: wrote {n} of {len(frame)} bytes')
        except PORT_ERRORS as exc:
            self._close()
            self._next_open_s = now + self.reconnect_period_s
            self._fault(now, f'serial write error on {self.port_name}: {exc}')
            return
        t_s = time.monotonic()                      # the bytes are in the output buffer now
        if self._last_write_s is not None and t_s - self._last_write_s > self.max_gap_s:
            self.late_ticks += 1
            self.post_log(f'TX gap {1e3 * (t_s - self._last_write_s):.0f} ms > {1e3 * self.max_gap_s:.0f} ms '
                          f'({self.late_ticks} late so far)')
        self._last_write_s = t_s
        self.last_frame = frame
        self.tx.tick(t_s)

    def _fault(self, now: float, reason: str) -> None:
        if reason != self.last_error:
            self.post_log(reason)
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
