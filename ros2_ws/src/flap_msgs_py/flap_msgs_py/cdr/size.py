"""Exact CDR size of an rclpy message, so bags hold the bytes a DDS publisher would send.

`rclpy.serialization.serialize_message` (rmw_fastrtps in Jazzy) returns a buffer of the *estimated*
size: for some messages (e.g. a JointState whose last sequence of float64 is empty) it carries up to
several trailing bytes that were never written (uninitialised memory). A DDS subscriber receives the
exact bytes instead. `cdr_size(msg)` computes that exact length (encapsulation header included) from
the message's fields with the plain CDR rules (XCDR1, alignment relative to the data after the
4-byte header, each primitive aligned to its size up to 8, strings as uint32 length + bytes + NUL,
sequences as uint32 count + elements, an empty sequence without element alignment), so the writer can
cut the buffer to it. Alignment padding inside rclpy's buffer is uninitialised too; `exact_cdr`
also zeroes it, so the bytes equal what a DDS subscriber receives and identical messages give
identical files. One size function per type is generated on first use and cached.
Returns None for types it does not size (wide strings, long double): the buffer is then kept as is.
"""
from __future__ import annotations

import re
from typing import Any, Callable

ENCAPSULATION_BYTES = 4
_PRIMITIVE_BYTES = {
    'boolean': 1, 'byte': 1, 'octet': 1, 'char': 1, 'int8': 1, 'uint8': 1,
    'int16': 2, 'uint16': 2, 'int32': 4, 'uint32': 4, 'float': 4,
    'int64': 8, 'uint64': 8, 'double': 8,
}
_UNSIZED = ('wstring', 'long double')
_SEQ = re.compile(r'^sequence<(.+?)(?:,\s*\d+)?>$')
_ARR = re.compile(r'^(.+)\[(\d+)\]$')
_STR = re.compile(r'^string(?:<=\d+)?$')

_sizers: dict[tuple, Callable | None] = {}


class _Unsized(Exception):
    pass


def _class_of(type_str: str):
    import importlib
    pkg, name = type_str.split('/')[0], type_str.split('/')[-1]
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


class _Gen:
    """Generates fn(m, p[, z]) -> p; with pads, z collects the (start, end) padding gaps."""

    def __init__(self, pads: bool):
        self.pads, self.lines, self.env = pads, [], {}

    def align(self, n: int, indent: str = '') -> None:
        if n == 1:
            return
        if self.pads:
            self.lines += [indent + f'q = (p + {n - 1}) & ~{n - 1}', indent + 'if q > p: z.append((p, q))',
                           indent + 'p = q']
        else:
            self.lines.append(indent + f'p = (p + {n - 1}) & ~{n - 1}')

    def element(self, t: str, var: str, indent: str) -> None:
        """Lines that advance p over one value `var` of type t."""
        if t.startswith(_UNSIZED):
            raise _Unsized(t)
        if t in _PRIMITIVE_BYTES:
            self.align(_PRIMITIVE_BYTES[t], indent)
            self.lines.append(indent + f'p += {_PRIMITIVE_BYTES[t]}')
        elif _STR.match(t):
            self.align(4, indent)
            self.lines.append(indent + f'p += 5 + len({var}.encode())')
        elif '/' in t:
            fn = f'_sz_{len(self.env)}'
            self.env[fn] = _sizer(_class_of(t), self.pads, strict=True)
            self.lines.append(indent + (f'p = {fn}({var}, p, z)' if self.pads else f'p = {fn}({var}, p)'))
        else:
            raise _Unsized(t)

    def field(self, t: str, var: str) -> None:
        m = _SEQ.match(t)
        if m:
            elem = m.group(1).strip()
            self.align(4)
            self.lines += [f'n = len({var})', 'p += 4']
            if elem in _PRIMITIVE_BYTES:
                size = _PRIMITIVE_BYTES[elem]
                self.lines.append('if n:')
                self.align(size, '    ')
                self.lines.append(f'    p += {size} * n')
            else:
                self.lines.append(f'for e in {var}:')
                self.element(elem, 'e', '    ')
            return
        m = _ARR.match(t)
        if m:
            elem, count = m.group(1).strip(), int(m.group(2))
            if elem in _PRIMITIVE_BYTES:
                self.align(_PRIMITIVE_BYTES[elem])
                self.lines.append(f'p += {_PRIMITIVE_BYTES[elem] * count}')
            else:
                self.lines.append(f'for e in {var}:')
                self.element(elem, 'e', '    ')
            return
        self.element(t, var, '')


def _sizer(cls, pads: bool = False, strict: bool = False) -> Callable | None:
    """fn(msg, p) -> p after the message (pads: fn(msg, p, gaps)); None if a field type is not sized."""
    key = (cls, pads)
    if key in _sizers:
        fn = _sizers[key]
        if fn is None and strict:
            raise _Unsized(cls.__name__)
        return fn
    gen = _Gen(pads)
    try:
        fields = cls.get_fields_and_field_types()
        if not fields:
            gen.lines.append('p += 1')        # an empty struct carries one (dummy) byte
        for name, t in fields.items():
            gen.field(t, f'm.{name}')
    except _Unsized:
        _sizers[key] = None
        if strict:
            raise
        return None
    src = (f'def size(m, p{", z" if pads else ""}):\n' + ''.join(f'    {line}\n' for line in gen.lines)
           + '    return p\n')
    exec(compile(src, f'<cdr size of {cls.__module__}.{cls.__name__}>', 'exec'), gen.env)  # noqa: S102 - generated above
    _sizers[key] = gen.env['size']
    return gen.env['size']


def padding_gaps(msg: Any) -> list[tuple[int, int]] | None:
    """Byte ranges (from the start of the buffer, header included) that are alignment padding."""
    fn = _sizer(type(msg), pads=True)
    if fn is None:
        return None
    gaps: list[tuple[int, int]] = []
    fn(msg, 0, gaps)
    return [(a + ENCAPSULATION_BYTES, b + ENCAPSULATION_BYTES) for a, b in gaps]


def exact_cdr(msg: Any, data: bytes) -> bytes:
    """rclpy's serialized bytes of msg cut to the exact length, with zeroed padding: the wire bytes."""
    fn = _sizer(type(msg), pads=True)
    if fn is None:
        return data
    gaps: list[tuple[int, int]] = []
    end = ENCAPSULATION_BYTES + fn(msg, 0, gaps)
    if end > len(data):          # not what this module expects: keep rclpy's bytes untouched
        return data
    if not gaps:
        return data[:end] if end < len(data) else data
    out = bytearray(data[:end])
    for a, b in gaps:
        out[a + ENCAPSULATION_BYTES:b + ENCAPSULATION_BYTES] = bytes(b - a)
    return bytes(out)


def cdr_size(msg: Any) -> int | None:
    """Exact serialized size in bytes (4-byte encapsulation header included), or None if not sized."""
    fn = _sizer(type(msg))
    if fn is None:
        return None
    return ENCAPSULATION_BYTES + fn(msg, 0)
