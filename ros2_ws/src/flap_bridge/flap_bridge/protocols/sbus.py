"""SBUS frames (Futaba serial bus): 25 bytes at 100000 baud 8E2 (electrically inverted on the wire).

    byte 0   header 0x0F
    1..22    16 channels x 11 bits packed LSB-first
    byte 23  flags: 0x01 digital channel 17, 0x02 digital channel 18, 0x04 frame lost, 0x08 failsafe
    byte 24  end byte 0x00

Scale used here (the common receiver convention): us = 880 + value / 1.6, i.e. 992 -> 1500 us,
172 -> 987.5 us, 1811 -> 2011.9 us; value = round((us - 880) x 1.6) clamped to 0..2047.
A pseudo-terminal does not invert bits: inversion is the job of the hardware line driver.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .packing import PACKED_BYTES, pack_channels, unpack_channels, us_to_value, value_to_us

NAME = 'sbus'
BAUDRATE = 100000
BYTESIZE, PARITY, STOPBITS = 8, 'E', 2
US_OFFSET = 880.0
SCALE_PER_US = 1.6
HEADER = 0x0F
END = 0x00
FRAME_LEN = 25
FLAG_CH17, FLAG_CH18, FLAG_FRAME_LOST, FLAG_FAILSAFE = 0x01, 0x02, 0x04, 0x08


@dataclass(frozen=True)
class SbusFlags:
    """The flags byte."""

    ch17: bool = False
    ch18: bool = False
    frame_lost: bool = False
    failsafe: bool = False

    def byte(self) -> int:
        return ((FLAG_CH17 if self.ch17 else 0) | (FLAG_CH18 if self.ch18 else 0)
                | (FLAG_FRAME_LOST if self.frame_lost else 0) | (FLAG_FAILSAFE if self.failsafe else 0))


def us_to_value_sbus(us: float) -> int:
    """Pulse width (us) -> SBUS channel value (clamped 0..2047)."""
    return us_to_value(us, US_OFFSET, SCALE_PER_US)


def value_to_us_sbus(value: int) -> float:
    """SBUS channel value -> pulse width (us)."""
    return value_to_us(value, US_OFFSET, SCALE_PER_US)


def encode(values: Sequence[int], flags: SbusFlags = SbusFlags()) -> bytes:
    """Channel values (up to 16, protocol units) -> one 25-byte SBUS frame."""
    return bytes([HEADER]) + pack_channels(values) + bytes([flags.byte(), END])


def decode(frame: bytes) -> tuple[SbusFlags, list[int]]:
    """One 25-byte SBUS frame -> (flags, 16 channel values)."""
    frame = bytes(frame)
    if len(frame) != FRAME_LEN:
        raise ValueError(f'SBUS frame must be {FRAME_LEN} bytes, got {len(frame)}')
    if frame[0] != HEADER or frame[-1] != END:
        raise ValueError(f'SBUS frame must start with 0x0f and end with 0x00, got 0x{frame[0]:02x} .. 0x{frame[-1]:02x}')
    f = frame[1 + PACKED_BYTES]
    flags = SbusFlags(bool(f & FLAG_CH17), bool(f & FLAG_CH18), bool(f & FLAG_FRAME_LOST), bool(f & FLAG_FAILSAFE))
    return flags, unpack_channels(frame[1:1 + PACKED_BYTES])
