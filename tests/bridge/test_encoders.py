"""Encoders against known frames, round trips through the decoders, the CLI, stream parsing."""
from __future__ import annotations

import random
import subprocess
import sys

import pytest

from flap_bridge.protocols import crsf, get_protocol, hex_bytes, multiprotocol, pack_channels, sbus, unpack_channels

MP_1024 = '55 03 00 00 00 04 20 00 01 08 40 00 02 10 80 00 04 20 00 01 08 40 00 02 10 80 00'
SBUS_992 = '0f e0 03 1f f8 c0 07 3e f0 81 0f 7c e0 03 1f f8 c0 07 3e f0 81 0f 7c 00 00'
CRSF_FRAME = '00 18 16 BD 08 9F F4 AE F7 BD EF 7D EF FB AD FD 45 2B 5A 01 00 00 00 00 00 6C'


def test_multiprotocol_frsky_d_all_1024():
    frame = get_protocol('multiprotocol', protocol=3, sub_protocol=0, rx_num=0, option=0).encode([1024] * 16)
    assert hex_bytes(frame) == MP_1024
    assert len(frame) == 27


def test_sbus_all_992():
    assert hex_bytes(get_protocol('sbus').encode([992] * 16)) == SBUS_992


def test_crsf_known_frame_decodes_with_valid_crc():
    frame = bytes.fromhex(CRSF_FRAME.replace(' ', ''))
    address, values = crsf.decode(frame)
    assert address == 0x00
    assert values[:4] == [189, 993, 978, 983]
    assert crsf.crc8_dvb_s2(frame[2:-1]) == 0x6C
    # re-encoding the decoded values with the same address gives the same bytes
    assert crsf.encode(values, address=0x00) == frame


def test_crsf_bad_crc_rejected():
    frame = bytearray.fromhex(CRSF_FRAME.replace(' ', ''))
    frame[5] ^= 0x01
    with pytest.raises(ValueError, match='CRC'):
        crsf.decode(bytes(frame))


def test_crc8_dvb_s2_check_value():
    # the catalogued check value of CRC-8/DVB-S2 over b'123456789' is 0xBC
    assert crsf.crc8_dvb_s2(b'123456789') == 0xBC


@pytest.mark.parametrize('name', ['multiprotocol', 'sbus', 'crsf'])
def test_round_trip_random_values(name):
    rng = random.Random(7)
    proto = get_protocol(name)
    for _ in range(200):
        values = [rng.randint(0, 2047) for _ in range(16)]
        assert proto.decode(proto.encode(values)) == values


def test_pack_unpack_single_bits():
    for ch in range(16):
        for bit in range(11):
            vals = [0] * 16
            vals[ch] = 1 << bit
            packed = pack_channels(vals)
            # LSB-first: channel ch bit b sits at absolute bit 11*ch + b
            pos = 11 * ch + bit
            assert packed[pos // 8] == 1 << (pos % 8)
            assert unpack_channels(packed) == vals


def test_multiprotocol_scale_and_clamp():
    p = get_protocol('multiprotocol')
    assert p.us_to_value(1500) == 1024
    assert p.us_to_value(900) == 64
    assert p.us_to_value(2100) == 1984
    assert p.us_to_value(100) == 0          # would be negative: clamped, not wrapped
    assert p.us_to_value(3000) == 2047      # would exceed 11 bits: clamped
    with pytest.raises(ValueError):
        p.encode([2048])
    with pytest.raises(ValueError):
        p.encode([-1])


def test_sbus_crsf_scale():
    for name in ('sbus', 'crsf'):
        p = get_protocol(name)
        assert p.us_to_value(1500) == 992
        assert abs(p.value_to_us(172) - 987.5) < 1e-9
        assert abs(p.value_to_us(1811) - 2011.875) < 1e-9


def test_multiprotocol_header_fields_round_trip():
    s = multiprotocol.MultiprotocolSettings(protocol=45, sub_protocol=5, rx_num=37, option=-12, low_power=True,
                                            disable_telemetry=True)
    frame = multiprotocol.encode([5] * 16, s)
    assert frame[0] == 0x54              # protocol 32..63 -> header 0x54
    assert frame[1] & 0x80 == 0          # no bind unless asked
    got, values = multiprotocol.decode(frame)
    assert got == s and values == [5] * 16
    short = multiprotocol.encode([5] * 16, multiprotocol.MultiprotocolSettings(frame_len=26))
    assert len(short) == 26
    bind = multiprotocol.encode([5] * 16, multiprotocol.MultiprotocolSettings(bind=True))
    assert bind[1] & 0x80


def test_sbus_flags_round_trip():
    flags = sbus.SbusFlags(ch17=True, frame_lost=True, failsafe=True)
    frame = sbus.encode([100] * 16, flags)
    assert frame[23] == 0x0D and frame[24] == 0x00
    assert sbus.decode(frame) == (flags, [100] * 16)


@pytest.mark.parametrize('name', ['multiprotocol', 'sbus', 'crsf'])
def test_stream_parser_finds_frames_in_noise(name):
    proto = get_protocol(name)
    frames = [[(i * 37 + k) % 2048 for k in range(16)] for i in range(20)]
    stream = b'\x01\x02garbage' + b''.join(proto.encode(v) for v in frames)
    parser = proto.parser()
    got = []
    for i in range(0, len(stream), 7):        # arbitrary chunking, as reads from a port
        got += parser.feed(stream[i:i + 7])
    assert got[-19:] == frames[-19:]
    assert len(got) >= 19


def _cli(*args):
    out = subprocess.run([sys.executable, '-m', 'flap_bridge.encode', *args], capture_output=True, text=True,
                         timeout=60)
    return out


def test_cli_vectors():
    assert _cli('--protocol', 'multiprotocol', '--values', ','.join(['1024'] * 16)).stdout.strip() == MP_1024
    assert _cli('--protocol', 'sbus', '--values', ','.join(['992'] * 16)).stdout.strip() == SBUS_992
    # 1500 us through the Multiprotocol scale is 1024
    assert _cli('--protocol', 'multiprotocol', '--us', ','.join(['1500'] * 16)).stdout.strip() == MP_1024
    crsf_out = _cli('--protocol', 'crsf', '--values', '189,993,978,983', '--address', '0').stdout.split()
    assert crsf_out[:3] == ['00', '18', '16'] and len(crsf_out) == 26


def test_cli_rejects_out_of_range_value():
    out = _cli('--protocol', 'sbus', '--values', '5000')
    assert out.returncode != 0 and 'channel 0' in out.stderr
