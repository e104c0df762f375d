"""CRSF (Crossfire / ExpressLRS) RC-channels-packed frames.

Frame: [address][length][type][payload ...][crc]; length counts type + payload + crc; the CRC is
CRC-8/DVB-S2 (polynomial 0xD5, init 0, no reflection, no final xor) over type and payload.
RC channels packed: type 0x16, payload 22 bytes = 16 channels x 11 bits LSB-first, so length 24 and a
26-byte frame. Address: 0xC8 (flight controller) by default; frames seen on the wire also use 0x00 /
0xEE. Line rate 420000 baud 8N1 (the common default of receivers and TX modules).
Scale (the CRSF convention): us = 1500 + (value - 992) x 5/8, i.e. value = round((us - 880) x 1.6),
172 -> 987.5 us, 992 -> 1500 us, 1811 -> 2011.9 us; clamped to 0..2047.
"""
from __future__ import annotations

from typing import Sequence

from .packing import PACKED_BYTES, pack_channels, unpack_channels, us_to_value, value_to_us

NAME = 'crsf'
BAUDRATE = 420000
BYTESIZE, PARITY, STOPBITS = 8, 'N', 1
US_OFFSET = 880.0
SCALE_PER_US = 1.6
ADDRESS_FLIGHT_CONTROLLER = 0xC8
TYPE_RC_CHANNELS_PACKED = 0x16
CRC_POLY = 0xD5
FRAME_LEN = 2 + 1 + PACKED_BYTES + 1   # 26


def _crc_table() -> tuple[int, ...]:
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = ((c << 1) ^ CRC_POLY) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        table.append(c)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc8_dvb_s2(data: bytes) -> int:
    """CRC-8/DVB-S2 (poly 0xD5, init 0x00, MSB first, no final xor) of data."""
    c = 0
    for b in bytes(data):
        c = _CRC_TABLE[c ^ b]
    return c


def us_to_value_crsf(us: float) -> int:
    """Pulse width (us) -> CRSF channel value (clamped 0..2047)."""
    return us_to_value(us, US_OFFSET, SCALE_PER_US)


def value_to_us_crsf(value: int) -> float:
    """CRSF channel value -> pulse width (us)."""
    return value_to_us(value, US_OFFSET, SCALE_PER_US)


def encode(values: Sequence[int], address: int = ADDRESS_FLIGHT_CONTROLLER) -> bytes:
    """Channel values (up to 16) -> one RC-channels-packed frame (26 bytes)."""
    if not 0 <= int(address) <= 0xFF:
        raise ValueError(f'CRSF address {address} must be one byte')
    body = bytes([TYPE_RC_CHANNELS_PACKED]) + pack_channels(values)
    return bytes([int(address), len(body) + 1]) + body + bytes([crc8_dvb_s2(body)])


def decode(frame: bytes) -> tuple[int, list[int]]:
    """One RC-channels-packed frame -> (address, 16 channel values). Raises ValueError on a bad CRC."""
    frame = bytes(frame)
    if len(frame) < 4:
        raise ValueError(f'CRSF frame too short ({len(frame)} bytes)')
    length = frame[1]
    if len(frame) != length + 2:
        raise ValueError(f'CRSF length byte says {length} (+2 = {length + 2} bytes), frame has {len(frame)}')
    body, crc = frame[2:-1], frame[-1]
    want = crc8_dvb_s2(body)
    if crc != want:
        raise ValueError(f'CRSF CRC 0x{crc:02x} does not match computed 0x{want:02x}')
    if body[0] != TYPE_RC_CHANNELS_PACKED:
        raise ValueError(f'CRSF frame type 0x{body[0]:02x} is not RC channels packed (0x16)')
    if len(body) != 1 + PACKED_BYTES:
        raise ValueError(f'RC channels payload must be {PACKED_BYTES} bytes, got {len(body) - 1}')
    return frame[0], unpack_channels(body[1:])
