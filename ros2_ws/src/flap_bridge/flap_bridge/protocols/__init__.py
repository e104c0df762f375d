"""RC serial protocols: encoders and decoders, pure Python (no ROS).

One small interface for the three protocols (`Protocol`): serial line settings, the us <-> value
scale, `encode(values) -> bytes`, `decode(frame) -> values` and a `FrameParser` that finds frames in
a byte stream (the simulator-side receiver uses it).

    p = get_protocol('multiprotocol', protocol=3, rx_num=0)
    frame = p.encode([p.us_to_value(1500)] * 16)

Modules: packing (11-bit channel packing), multiprotocol, sbus, crsf.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

from . import crsf, multiprotocol, sbus
from .packing import CHANNEL_COUNT, CHANNEL_MAX, check_channels, pack_channels, unpack_channels

PROTOCOL_NAMES = ('multiprotocol', 'sbus', 'crsf')


@dataclass(frozen=True)
class Protocol:
    """One RC serial protocol with fixed header settings.

    name; baudrate, bytesize, parity ('E'/'N'), stopbits: the serial line; us_offset (us at value 0) and
    scale_per_us (value units per us): value = round((us - us_offset) x scale_per_us), clamped 0..2047.
    """

    name: str
    baudrate: int
    bytesize: int
    parity: str
    stopbits: int
    us_offset: float
    scale_per_us: float
    frame_len: int
    _encode: Callable[[Sequence[int]], bytes] = field(repr=False)
    _decode: Callable[[bytes], list[int]] = field(repr=False)
    _is_header: Callable[[int], bool] = field(repr=False)

    def us_to_value(self, us: float) -> int:
        """Pulse width (us) -> channel value, clamped to 0..2047 so it cannot wrap."""
        v = int(round((float(us) - self.us_offset) * self.scale_per_us))
        return min(max(v, 0), CHANNEL_MAX)

    def value_to_us(self, value: int) -> float:
        """Channel value -> pulse width (us)."""
        return self.us_offset + float(value) / self.scale_per_us

    def encode(self, values: Sequence[int]) -> bytes:
        """Channel values (up to 16, protocol units) -> one frame."""
        return self._encode(values)

    def encode_us(self, us: Sequence[float]) -> bytes:
        """Pulse widths (us, up to 16) -> one frame; missing channels are 0 (protocol units)."""
        return self._encode([self.us_to_value(u) for u in us])

    def decode(self, frame: bytes) -> list[int]:
        """One frame -> 16 channel values. Raises ValueError on a malformed frame."""
        return self._decode(frame)

    def parser(self) -> 'FrameParser':
        """A stream parser for this protocol."""
        return FrameParser(self)


class FrameParser:
    """Finds frames in a byte stream: feed(bytes) -> list of decoded channel lists.

    Scans for a header byte, takes frame_len bytes and keeps the frame if it decodes (SBUS: end byte;
    CRSF: CRC; Multiprotocol has no checksum, so a frame also needs the next byte to be a header or
    the end of the data read so far). Bytes that do not start a valid frame are dropped and counted.
    """

    def __init__(self, protocol: Protocol, max_buffer: int = 4096):
        self.protocol = protocol
        self.buffer = bytearray()
        self.dropped_bytes = 0
        self.frames = 0
        self.max_buffer = max_buffer

    def feed(self, data: bytes) -> list[list[int]]:
        p = self.protocol
        self.buffer += data
        out: list[list[int]] = []
        n = p.frame_len
        while len(self.buffer) >= n:
            if not p._is_header(self.buffer[0]):
                del self.buffer[0]
                self.dropped_bytes += 1
                continue
            candidate = bytes(self.buffer[:n])
            try:
                values = p.decode(candidate)
            except ValueError:
                del self.buffer[0]
                self.dropped_bytes += 1
                continue
            if p.name == 'multiprotocol' and len(self.buffer) > n and not p._is_header(self.buffer[n]):
                del self.buffer[0]
                self.dropped_bytes += 1
                continue
            del self.buffer[:n]
            self.frames += 1
            out.append(values)
        if len(self.buffer) > self.max_buffer:
            self.dropped_bytes += len(self.buffer)
            self.buffer.clear()
        return out


def get_protocol(name: str, **settings) -> Protocol:
    """The Protocol called name ('multiprotocol', 'sbus', 'crsf').

    multiprotocol settings: protocol, sub_protocol, rx_num, option, low_power, frame_len (26/27), bind...
    crsf settings: address. sbus: none (flags are set per frame by the TX loop if needed).
    """
    if name == 'multiprotocol':
        mp = multiprotocol.MultiprotocolSettings(**settings).check()
        return Protocol(name, multiprotocol.BAUDRATE, multiprotocol.BYTESIZE, multiprotocol.PARITY,
                        multiprotocol.STOPBITS, multiprotocol.US_OFFSET, multiprotocol.SCALE_PER_US, mp.frame_len,
                        lambda v: multiprotocol.encode(v, mp), lambda f: multiprotocol.decode(f)[1],
                        lambda b: b in (multiprotocol.HEADER_LOW, multiprotocol.HEADER_HIGH))
    if name == 'sbus':
        if settings:
            raise ValueError(f'sbus takes no settings, got {sorted(settings)}')
        return Protocol(name, sbus.BAUDRATE, sbus.BYTESIZE, sbus.PARITY, sbus.STOPBITS, sbus.US_OFFSET,
                        sbus.SCALE_PER_US, sbus.FRAME_LEN, lambda v: sbus.encode(v), lambda f: sbus.decode(f)[1],
                        lambda b: b == sbus.HEADER)
    if name == 'crsf':
        address = int(settings.pop('address', crsf.ADDRESS_FLIGHT_CONTROLLER))
        if settings:
            raise ValueError(f'crsf takes only address, got {sorted(settings)}')
        return Protocol(name, crsf.BAUDRATE, crsf.BYTESIZE, crsf.PARITY, crsf.STOPBITS, crsf.US_OFFSET,
                        crsf.SCALE_PER_US, crsf.FRAME_LEN, lambda v: crsf.encode(v, address),
                        lambda f: crsf.decode(f)[1], lambda b: True)
    raise ValueError(f'unknown RC protocol {name!r}: choose one of {", ".join(PROTOCOL_NAMES)}')


def hex_bytes(data: bytes) -> str:
    """Lowercase hex bytes separated by spaces ('55 03 00 ...')."""
    return ' '.join(f'{b:02x}' for b in bytes(data))


__all__ = ['PROTOCOL_NAMES', 'Protocol', 'FrameParser', 'get_protocol', 'hex_bytes', 'pack_channels',
           'unpack_channels', 'check_channels', 'CHANNEL_COUNT', 'CHANNEL_MAX', 'multiprotocol', 'sbus', 'crsf']
