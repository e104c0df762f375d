"""`python -m flap_bridge.encode`: print one RC frame as lowercase hex bytes separated by spaces.

    python -m flap_bridge.encode --protocol multiprotocol --values 1024,1024,...
    python -m flap_bridge.encode --protocol sbus --us 1500,1500,900,1500

--values are protocol units (11-bit channel values 0..2047); --us pulse widths through the
protocol's scale. Missing channels (up to 16) are 0. Multiprotocol defaults: protocol 3 (FrSky D),
sub-protocol 0, RX 0, option 0, 27-byte frames.
"""
from __future__ import annotations

import argparse
import math
import sys

from .protocols import CHANNEL_COUNT, PROTOCOL_NAMES, get_protocol, hex_bytes


def _numbers(text: str, kind):
    try:
        values = [kind(x) for x in text.split(',') if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected comma-separated numbers, got {text!r}') from None
    bad = [v for v in values if not math.isfinite(v)]
    if bad:
        raise argparse.ArgumentTypeError(f'{bad[0]!r} in {text!r} is not a finite number; give finite values')
    return values


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m flap_bridge.encode', description=__doc__.split('\n')[0])
    ap.add_argument('--protocol', required=True, choices=PROTOCOL_NAMES)
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument('--values', type=lambda s: _numbers(s, int), help='channel values, protocol units')
    group.add_argument('--us', type=lambda s: _numbers(s, float), help='pulse widths, us')
    ap.add_argument('--mp-protocol', type=int, default=3, help='Multiprotocol protocol number (default 3, FrSky D)')
    ap.add_argument('--sub-protocol', type=int, default=0)
    ap.add_argument('--rx', type=int, default=0, help='Multiprotocol RX number')
    ap.add_argument('--option', type=int, default=0, help='Multiprotocol option byte (-128..127)')
    ap.add_argument('--frame-len', type=int, default=27, choices=(26, 27))
    ap.add_argument('--low-power', action='store_true')
    ap.add_argument('--bind', action='store_true', help='set the bind bit (only when binding a receiver)')
    ap.add_argument('--address', type=lambda s: int(s, 0), default=0xC8, help='CRSF address byte (default 0xc8)')
    args = ap.parse_args(argv)
    if args.protocol == 'multiprotocol':
        proto = get_protocol('multiprotocol', protocol=args.mp_protocol, sub_protocol=args.sub_protocol,
                             rx_num=args.rx, option=args.option, frame_len=args.frame_len,
                             low_power=args.low_power, bind=args.bind)
    elif args.protocol == 'crsf':
        proto = get_protocol('crsf', address=args.address)
    else:
        proto = get_protocol('sbus')
    items = args.values if args.values is not None else args.us
    if len(items) > CHANNEL_COUNT:
        ap.error(f'{len(items)} channels given; frames carry {CHANNEL_COUNT}')
    try:
        frame = proto.encode(args.values) if args.values is not None else proto.encode_us(args.us)
    except ValueError as exc:
        ap.error(str(exc))
    print(hex_bytes(frame))
    return 0


if __name__ == '__main__':
    sys.exit(main())
