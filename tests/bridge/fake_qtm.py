"""A small fake QTM RT server for tests: asyncio, 127.0.0.1 only, bounded in time.

It speaks the part of the QTM RT protocol (little-endian) the bridge's qtm-rt client uses:
packets are [uint32 size incl. this 8-byte header][uint32 type][payload]; type 0 error, 1 command,
2 XML, 3 data, 4 no more data. On connect it sends the command string 'QTM RT Interface connected';
'Version X' -> 'Version set to X'; 'GetParameters 6D' -> XML with the body names;
'StreamFrames <frames> 6D' -> data packets at rate_hz: [int64 timestamp us][uint32 frame number]
[uint32 component count = 1], then the 6D component [uint32 size][uint32 type = 5][int32 body count]
[int16 2D drop rate][int16 out-of-sync rate] and per body 3 float32 position (mm) + 9 float32 rotation
(column-major); 'StreamFrames Stop' ends the stream. Frames come from frame_fn(k) -> list of
(position_mm, R) per body, NaN allowed.
"""
from __future__ import annotations

import asyncio
import struct
import threading

import numpy as np

HEADER = struct.Struct('<II')
T_ERROR, T_COMMAND, T_XML, T_DATA = 0, 1, 2, 3
COMPONENT_6D = 5


def packet(ptype: int, payload: bytes) -> bytes:
    return HEADER.pack(HEADER.size + len(payload), ptype) + payload


def text_packet(ptype: int, text: str) -> bytes:
    return packet(ptype, text.encode() + b'\x00')


def data_packet(timestamp_us: int, frame_number: int, bodies) -> bytes:
    body_bytes = b''
    for pos_mm, R in bodies:
        body_bytes += struct.pack('<3f', *[float(v) for v in pos_mm])
        body_bytes += struct.pack('<9f', *[float(v) for v in np.asarray(R, dtype=float).T.reshape(9)])
    comp = struct.pack('<ihh', len(bodies), 0, 0) + body_bytes
    comp = struct.pack('<II', 8 + len(comp), COMPONENT_6D) + comp
    return packet(T_DATA, struct.pack('<qII', timestamp_us, frame_number, 1) + comp)


class FakeQtm:
    """Run with `with FakeQtm(body_names, frame_fn, rate_hz) as srv:`; srv.port is the bound port."""

    def __init__(self, body_names, frame_fn, rate_hz: float = 100.0, max_time_s: float = 30.0):
        self.body_names = list(body_names)
        self.frame_fn = frame_fn
        self.period_s = 1.0 / rate_hz
        self.max_time_s = max_time_s
        self.commands: list[str] = []
        self.frames_sent = 0
        self.port = None
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._thread_main, daemon=True)
        self._loop = None
        self._done = None
        self._writers = []

    def __enter__(self):
        self._thread.start()
        if not self._ready.wait(5):
            raise RuntimeError('fake QTM server did not start')
        return self

    def __exit__(self, *exc):
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._done.set)
        self._thread.join(5)

    def drop_clients(self):
        """Close every client connection (a QTM restart, a cable pulled)."""
        def _close():
            for w in self._writers:
                w.close()
        self._loop.call_soon_threadsafe(_close)

    def _thread_main(self):
        self._loop = asyncio.new_event_loop()
        self._loop.run_until_complete(self._main())
        self._loop.close()

    async def _main(self):
        self._done = asyncio.Event()
        server = await asyncio.start_server(self._client, host='127.0.0.1', port=0)
        self.port = server.sockets[0].getsockname()[1]
        self._ready.set()
        try:
            await asyncio.wait_for(self._done.wait(), self.max_time_s)
        except asyncio.TimeoutError:
            pass
        server.close()
        for w in self._writers:
            w.close()
        await server.wait_closed()

    def _xml(self) -> str:
        bodies = ''.join(f'<Body><Name>{n}</Name><Enabled>true</Enabled></Body>' for n in self.body_names)
        return f'<QTM_Parameters_Ver_1.25><The_6D><Bodies>{len(self.body_names)}</Bodies>{bodies}</The_6D></QTM_Parameters_Ver_1.25>'

    async def _client(self, reader, writer):
        self._writers.append(writer)
        writer.write(text_packet(T_COMMAND, 'QTM RT Interface connected'))
        stream = None
        try:
            while True:
                head = await reader.readexactly(HEADER.size)
                size, ptype = HEADER.unpack(head)
                body = await reader.readexactly(size - HEADER.size)
                cmd = body.rstrip(b'\x00').decode()
                self.commands.append(cmd)
                words = cmd.lower().split()
                if words[:1] == ['version']:
                    writer.write(text_packet(T_COMMAND, f'Version set to {words[1]}'))
                elif words[:2] == ['getparameters', '6d']:
                    writer.write(text_packet(T_XML, self._xml()))
                elif words[:2] == ['streamframes', 'stop']:
                    if stream:
                        stream.cancel()
                elif words[:1] == ['streamframes'] and '6d' in words:
                    stream = asyncio.ensure_future(self._stream(writer))
                else:
                    writer.write(text_packet(T_ERROR, f'unsupported command {cmd}'))
                await writer.drain()
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            if stream:
                stream.cancel()
            writer.close()

    async def _stream(self, writer):
        loop = asyncio.get_running_loop()
        t0 = loop.time()
        k = 0
        while not writer.is_closing():
            writer.write(data_packet(int(k * self.period_s * 1e6), k, self.frame_fn(k)))
            self.frames_sent += 1
            k += 1
            await asyncio.sleep(max(0.0, t0 + k * self.period_s - loop.time()))
