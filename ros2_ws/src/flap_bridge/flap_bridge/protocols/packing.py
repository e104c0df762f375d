"""16 channels x 11 bits packed LSB-first into 22 bytes: the layout SBUS, CRSF and Multiprotocol share.

Channel 0's least significant bit is bit 0 of byte 0; each following channel continues at the next
bit. Values are protocol units (0..2047).
"""
from __future__ import annotations

from typing import Sequence

CHANNEL_COUNT = 16
CHANNEL_BITS = 11
CHANNEL_MAX = (1 << CHANNEL_BITS) - 1          # 2047
PACKED_BYTES = CHANNEL_COUNT * CHANNEL_BITS // 8  # 22


def check_channels(values: Sequence[int], count: int = CHANNEL_COUNT) -> list[int]:
    """Validate channel values (integers 0..2047, at most `count` of them); pad to `count` with 0.

    Raises ValueError naming the offending channel, so a bad value can never wrap silently.
    """
    vals = list(values)
    if len(vals) > count:
        raise ValueError(f'{len(vals)} channel values given; the frame carries at most {count}')
    out = []
    for i, v in enumerate(vals):
        if isinstance(v, bool) or int(v) != v:
            raise ValueError(f'channel {i}: value {v!r} is not an integer in protocol units')
        v = int(v)
        if not 0 <= v <= CHANNEL_MAX:
            raise ValueError(f'channel {i}: value {v} outside 0..{CHANNEL_MAX} (11 bits); clamp it first')
        out.append(v)
    return out + [0] * (count - len(out))


def pack_channels(values: Sequence[int]) -> bytes:
    """16 channel values (0..2047; fewer are padded with 0) -> 22 bytes, LSB-first."""
    vals = check_channels(values)
    acc = 0
    for i, v in enumerate(vals):
        acc |= v << (i * CHANNEL_BITS)
    return acc.to_bytes(PACKED_BYTES, 'little')


def unpack_channels(data: bytes) -> list[int]:
    """22 bytes -> 16 channel values (the inverse of pack_channels)."""
    if len(data) != PACKED_BYTES:
        raise ValueError(f'packed channel block must be {PACKED_BYTES} bytes, got {len(data)}')
    acc = int.from_bytes(bytes(data), 'little')
    return [(acc >> (i * CHANNEL_BITS)) & CHANNEL_MAX for i in range(CHANNEL_COUNT)]


def us_to_value(us: float, offset_us: float, scale_per_us: float) -> int:
    """Pulse width (us) -> channel value round((us - offset) * scale), clamped to 0..2047."""
    v = int(round((float(us) - offset_us) * scale_per_us))
    return min(max(v, 0), CHANNEL_MAX)


def value_to_us(value: int, offset_us: float, scale_per_us: float) -> float:
    """Channel value -> pulse width (us): the inverse of us_to_value (before rounding)."""
    return offset_us + float(value) / scale_per_us
