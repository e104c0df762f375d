"""Direct Qualisys input: the qtm-rt client (QTM RT protocol over TCP) in a thread of its own.

The client connects to QTM's RT server (little-endian port, 22223 by default), negotiates the RT
protocol version, asks 'GetParameters 6D' for the 6DOF body names (XML; the body's index in that
list is its index in every 6D data frame), then 'StreamFrames <frames> 6D'. Each data frame carries,
per body, the position in mm and the 3x3 rotation matrix stored column-major (body axes in the QTM
global frame, i.e. R body->world); an untracked body has NaN in every field. QTM's global frame must
be set up z-up (ENU) with its origin where the world frame should be: the bridge only converts mm to m.

    client = QualisysClient('127.0.0.1', 22223, 'flapper', on_frame=lambda t_ns, p_m, R, now_s: ...)
    client.start(); ...; client.stop()

on_frame gets the QTM timestamp (us -> ns; the source clock, used for rates), position (m), R and
the monotonic arrival time. Disconnects are retried every reconnect_period_s; a missing body name is
an error naming the bodies QTM has.
"""
from __future__ import annotations

import asyncio
import threading
import time
import xml.etree.ElementTree as ET
from typing import Callable

import numpy as np

MM_TO_M = 1e-3
US_TO_NS = 1000


def body_names_from_xml(xml: bytes | str) -> list[str]:
    """6DOF body names, in frame order, from a 'GetParameters 6D' XML answer."""
    text = xml.decode('utf-8', 'replace') if isinstance(xml, (bytes, bytearray)) else xml
    root = ET.fromstring(text.strip().rstrip('\x00'))
    return [(b.findtext('Name') or '').strip() for six_d in root.iter('The_6D') for b in six_d.findall('Body')]


def rotation_from_column_major(matrix) -> np.ndarray:
    """QTM's 9 floats (column-major) -> 3x3 R (row i, column j)."""
    return np.asarray(matrix, dtype=float).reshape(3, 3).T


class QualisysClient:
    """qtm-rt streaming client thread. Stats: connected, frames, last_error, body_index."""

    def __init__(self, host: str, port: int, body: str, on_frame: Callable, version: str = '1.25',
                 frames: str = 'allframes', reconnect_period_s: float = 1.0, timeout_s: float = 2.0,
                 log: Callable[[str], None] | None = None):
        self.host, self.port, self.body = host, int(port), body
        self.on_frame = on_frame
        self.version, self.frames_arg = version, frames
        self.reconnect_period_s, self.timeout_s = float(reconnect_period_s), float(timeout_s)
        self.log = log or (lambda msg: None)
        self.connected = False
        self.frames = 0
        self.last_error = ''
        self.body_index: int | None = None
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._started = threading.Event()

    def start(self) -> 'QualisysClient':
        self._thread = threading.Thread(target=self._thread_main, name='flap_bridge_qtm', daemon=True)
        self._thread.start()
        self._started.wait(5.0)
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        if self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        if self._thread is not None:
            self._thread.join(timeout_s)

    # ---------------------------------------------------------------- asyncio side
    def _thread_main(self) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop
        try:
            loop.run_until_complete(self._main())
        finally:
            loop.close()

    def _error(self, msg: str) -> None:
        if msg != self.last_error:
            self.log(msg)
        self.last_error = msg

    async def _main(self) -> None:
        import qtm_rt
        self._stop = asyncio.Event()
        self._started.set()
        while not self._stop.is_set():
            lost = asyncio.Event()
            conn = await qtm_rt.connect(self.host, self.port, version=self.version, timeout=self.timeout_s,
                                        on_disconnect=lambda exc: lost.set())
            if conn is None:
                self._error(f'QTM RT: cannot connect to {self.host}:{self.port}')
                await self._sleep(self.reconnect_period_s)
                continue
            try:
                xml = await conn.get_parameters(parameters=['6d'])
                names = body_names_from_xml(xml)
                if self.body not in names:
                    self._error(f'QTM RT: no 6DOF body named {self.body!r}; QTM has {names}. '
                                'Fix: set mocap.qualisys.body in config/bridge.yaml')
                    conn.disconnect()
                    await self._sleep(self.reconnect_period_s)
                    continue
                self.body_index = names.index(self.body)
                await conn.stream_frames(frames=self.frames_arg, components=['6d'], on_packet=self._on_packet)
                self.connected = True
                self.log(f'QTM RT: streaming body {self.body!r} (index {self.body_index}) from '
                         f'{self.host}:{self.port}')
                stop_task = asyncio.ensure_future(self._stop.wait())
                lost_task = asyncio.ensure_future(lost.wait())
                await asyncio.wait({stop_task, lost_task}, return_when=asyncio.FIRST_COMPLETED)
                stop_task.cancel()
                lost_task.cancel()
                if lost.is_set():
                    self._error('QTM RT: connection lost; reconnecting')
            except Exception as exc:  # noqa: BLE001 - any protocol failure: report, then reconnect
                self._error(f'QTM RT: {type(exc).__name__}: {exc}')
            finally:
                self.connected = False
                if conn.has_transport():
                    try:
                        await conn.stream_frames_stop()
                    except Exception:  # noqa: BLE001 - the link may be gone already
                        pass
                    conn.disconnect()
            await self._sleep(self.reconnect_period_s)

    async def _sleep(self, s: float) -> None:
        try:
            await asyncio.wait_for(self._stop.wait(), s)
        except asyncio.TimeoutError:
            pass

    def _on_packet(self, packet) -> None:
        now_s = time.monotonic()
        got = packet.get_6d()
        if got is None:
            return
        _, bodies = got
        if self.body_index is None or self.body_index >= len(bodies):
            self._error(f'QTM RT: frame has {len(bodies)} bodies, body index {self.body_index} missing')
            return
        position, rotation = bodies[self.body_index]
        p_m = np.array([position.x, position.y, position.z], dtype=float) * MM_TO_M
        R = rotation_from_column_major(rotation.matrix)
        self.frames += 1
        self.on_frame(int(packet.timestamp) * US_TO_NS, p_m, R, now_s)
