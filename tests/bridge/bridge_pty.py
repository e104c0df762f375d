"""Helper for the bridge tests: a pseudo-terminal standing in for the TX module's serial port.

`PtyPort` opens a pty pair; the bridge opens the slave through a symlink (so an "unplug" can close the
master and remove the link, and a "replug" can make a new pair behind the same path); a reader thread
on the master records every chunk with its monotonic arrival time and parses frames.
"""
from __future__ import annotations

import os
import threading
import time

from flap_bridge.protocols import Protocol


class PtyPort:
    def __init__(self, link_path: str, protocol: Protocol):
        self.link = link_path
        self.protocol = protocol
        self.frames: list[tuple[float, list[int]]] = []   # (arrival monotonic s, channel values)
        self.lock = threading.Lock()
        self.master = None
        self._thread = None
        self._stop = threading.Event()
        self.plug()

    def plug(self) -> None:
        self.master, slave = os.openpty()
        self.slave_name = os.ttyname(slave)
        # keep the slave open on our side too, so the master never sees a hang-up between bridge reopens
        self._slave_fd = slave
        if os.path.lexists(self.link):
            os.unlink(self.link)
        os.symlink(self.slave_name, self.link)
        self._stop.clear()
        self._parser = self.protocol.parser()
        self._thread = threading.Thread(target=self._read, args=(self.master,), daemon=True)
        self._thread.start()

    def unplug(self) -> None:
        self._stop.set()
        self._thread.join(2)
        os.unlink(self.link)
        os.close(self.master)
        os.close(self._slave_fd)

    def _read(self, fd: int) -> None:
        import select
        while not self._stop.is_set():
            r, _, _ = select.select([fd], [], [], 0.05)
            if not r:
                continue
            try:
                data = os.read(fd, 4096)
            except OSError:
                return
            t = time.monotonic()
            frames = self._parser.feed(data)
            with self.lock:
                self.frames += [(t, f) for f in frames]

    def snapshot(self) -> list[tuple[float, list[int]]]:
        with self.lock:
            return list(self.frames)

    def wait_frames(self, n: int, timeout_s: float = 5.0) -> list[tuple[float, list[int]]]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            snap = self.snapshot()
            if len(snap) >= n:
                return snap
            time.sleep(0.01)
        raise AssertionError(f'only {len(self.snapshot())} frames arrived within {timeout_s} s (wanted {n})')

    def close(self) -> None:
        if not self._stop.is_set():
            self.unplug()
