"""The DIY Multiprotocol TX module's serial protocol (the authors' link to the robot's receiver).

Line: 100000 baud, 8 data bits, even parity, 2 stop bits (8E2), like SBUS but not inverted.
Frame (26 bytes, or 27 with the optional last byte):

    byte 0   header: 0x55 for protocol numbers 0..31, 0x54 for 32..63 (channel frames).
    byte 1   protocol number bits 0..4 | range check 0x20 | autobind 0x40 | bind 0x80
    byte 2   RX number bits 0..3 | sub-protocol (type) bits 4..6 << 4 | low power 0x80
    byte 3   option byte (signed -128..127, sent as two's complement)
    4..25    16 channels x 11 bits packed LSB-first (as SBUS)
    byte 26  (27-byte frames) protocol bits 6..7 << 6 | RX number bits 4..5 << 4 |
             telemetry invert 0x08 | disable telemetry 0x02 | disable channel mapping 0x01

Channel scale: value = round((us - 860) x 1.6), i.e. 1500 us -> 1024, 900 us -> 64, 2100 us -> 1984,
clamped to 0..2047 so it cannot wrap. Binding is only requested explicitly (bind=True).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .packing import PACKED_BYTES, pack_channels, unpack_channels, us_to_value, value_to_us

NAME = 'multiprotocol'
BAUDRATE = 100000
BYTESIZE, PARITY, STOPBITS = 8, 'E', 2
US_OFFSET = 860.0        # us at channel value 0
SCALE_PER_US = 1.6       # channel value units per us

HEADER_LOW = 0x55        # protocol 0..31
HEADER_HIGH = 0x54       # protocol 32..63
BIND_BIT = 0x80
AUTOBIND_BIT = 0x40
RANGE_CHECK_BIT = 0x20
LOW_POWER_BIT = 0x80
FRAME_LEN_SHORT = 26
FRAME_LEN_LONG = 27
PROTOCOL_MAX = 255       # 27-byte frames carry 8 protocol bits
RX_MAX = 63              # 27-byte frames carry 6 RX-number bits


@dataclass(frozen=True)
class MultiprotocolSettings:
    """Header fields: protocol number (3 = FrSky D), sub-protocol 0..7, RX number, option, flags."""

    protocol: int = 3
    sub_protocol: int = 0
    rx_num: int = 0
    option: int = 0
    low_power: bool = False
    frame_len: int = FRAME_LEN_LONG
    bind: bool = False
    range_check: bool = False
    autobind: bool = False
    disable_telemetry: bool = False
    disable_ch_mapping: bool = False
    telemetry_invert: bool = False

    def check(self) -> 'MultiprotocolSettings':
        """Raise ValueError naming a field outside what the frame can carry."""
        if self.frame_len not in (FRAME_LEN_SHORT, FRAME_LEN_LONG):
            raise ValueError(f'frame_len {self.frame_len}: use 26 or 27')
        pmax = PROTOCOL_MAX if self.frame_len == FRAME_LEN_LONG else 63
        rmax = RX_MAX if self.frame_len == FRAME_LEN_LONG else 15
        for name, val, lo, hi in (('protocol', self.protocol, 0, pmax), ('sub_protocol', self.sub_protocol, 0, 7),
                                  ('rx_num', self.rx_num, 0, rmax), ('option', self.option, -128, 127)):
            if not lo <= int(val) <= hi:
                raise ValueError(f'{name} {val} out of range {lo}..{hi} for {self.frame_len}-byte frames')
        return self


def us_to_value_mp(us: float) -> int:
    """Pulse width (us) -> Multiprotocol channel value (clamped 0..2047)."""
    return us_to_value(us, US_OFFSET, SCALE_PER_US)


def value_to_us_mp(value: int) -> float:
    """Multiprotocol channel value -> pulse width (us)."""
    return value_to_us(value, US_OFFSET, SCALE_PER_US)


def encode(values: Sequence[int], settings: MultiprotocolSettings = MultiprotocolSettings()) -> bytes:
    """Channel values (protocol units, up to 16) -> one Multiprotocol channel frame."""
    s = settings.check()
    proto = int(s.protocol)
    header = HEADER_LOW if (proto & 0x20) == 0 else HEADER_HIGH
    b1 = (proto & 0x1F) | (BIND_BIT if s.bind else 0) | (AUTOBIND_BIT if s.autobind else 0) \
        | (RANGE_CHECK_BIT if s.range_check else 0)
    b2 = (s.rx_num & 0x0F) | ((s.sub_protocol & 0x07) << 4) | (LOW_POWER_BIT if s.low_power else 0)
    b3 = int(s.option) & 0xFF
    frame = bytes([header, b1, b2, b3]) + pack_channels(values)
    if s.frame_len == FRAME_LEN_LONG:
        b26 = (proto & 0xC0) | (((s.rx_num >> 4) & 0x03) << 4) | (0x08 if s.telemetry_invert else 0) \
            | (0x02 if s.disable_telemetry else 0) | (0x01 if s.disable_ch_mapping else 0)
        frame += bytes([b26])
    return frame


def decode(frame: bytes) -> tuple[MultiprotocolSettings, list[int]]:
    """One Multiprotocol channel frame (26 or 27 bytes) -> (settings, 16 channel values)."""
    frame = bytes(frame)
    if len(frame) not in (FRAME_LEN_SHORT, FRAME_LEN_LONG):
        raise ValueError(f'Multiprotocol frame must be 26 or 27 bytes, got {len(frame)}')
    if frame[0] not in (HEADER_LOW, HEADER_HIGH):
        raise ValueError(f'Multiprotocol header 0x{frame[0]:02x} is not a channel frame (0x55 / 0x54)')
    proto = (frame[1] & 0x1F) | (0x20 if frame[0] == HEADER_HIGH else 0)
    rx = frame[2] & 0x0F
    disable_tel = disable_map = tel_inv = False
    if len(frame) == FRAME_LEN_LONG:
        b26 = frame[26]
        proto |= b26 & 0xC0
        rx |= ((b26 >> 4) & 0x03) << 4
        tel_inv, disable_tel, disable_map = bool(b26 & 0x08), bool(b26 & 0x02), bool(b26 & 0x01)
    option = frame[3] - 256 if frame[3] > 127 else frame[3]
    settings = MultiprotocolSettings(
        protocol=proto, sub_protocol=(frame[2] >> 4) & 0x07, rx_num=rx, option=option,
        low_power=bool(frame[2] & LOW_POWER_BIT), frame_len=len(frame), bind=bool(frame[1] & BIND_BIT),
        range_check=bool(frame[1] & RANGE_CHECK_BIT), autobind=bool(frame[1] & AUTOBIND_BIT),
        disable_telemetry=disable_tel, disable_ch_mapping=disable_map, telemetry_invert=tel_inv)
    return settings, unpack_channels(frame[4:4 + PACKED_BYTES])
