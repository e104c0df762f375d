"""Exact CDR size of an rclpy message, so bags hold the bytes a DDS publisher would send.

`rclpy.serialization.serialize_message` (rmw_fastrtps in Jazzy) returns a buffer of the *estimated*
size: for some messages (e.g. a JointState whose last sequence of float64 is empty) it carries up to
several trailing bytes that were never written (uninitialised memory). A DDS subscriber receives the
exact bytes instead. `cdr_size(msg)` computes that exact length (encapsulation header included) from
the message's fields with the plain CDR rules (XCDR1, alignment relative to the data after the
4-byte header, each primitive aligned to its size up to 8, strings as uint32 length + bytes + NUL,
sequences as uint32 count + elements, an empty sequence without element alignment), so the writer can
cut the buffer to it. One size function per type is generated on first use and cached.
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

_sizers: dict[type, Callable | None] = {}


class _Unsized(Exception):
    pass


def _class_of(type_str: str):
    import importlib
    pkg, name = type_str.split('/')[0], type_str.split('/')[-1]
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def _align(n: int) -> str:
    return '' if n == 1 else f'p = (p + {n - 1}) & ~{n - 1}'


def _element(t: str, var: str, lines: list[str], indent: str, env: dict) -> None:
    """Lines that advance p over one value `var` of type t."""
    if t.startswith(_UNSIZED):
        raise _Unsized(t)
    if t in _PRIMITIVE_BYTES:
        n = _PRIMITIVE_BYTES[t]
        if n > 1:
            lines.append(indent + _align(n))
        lines.append(indent + f'p += {n}')
    elif _STR.match(t):
        lines.append(indent + 'p = (p + 3) & ~3')
        lines.append(indent + f'p += 5 + len({var}.encode())')
    elif '/' in t:
        fn = f'_sz_{len(env)}'
        env[fn] = _sizer(_class_of(t), strict=True)
        lines.append(indent + f'p = {fn}({var}, p)')
    else:
        raise _Unsized(t)


def _field(t: str, var: str, lines: list[str], env: dict) -> None:
    m = _SEQ.match(t)
    if m:
        elem = m.group(1).strip()
        lines.append('p = (p + 3) & ~3')
        lines.append(f'n = len({var})')
        lines.append('p += 4')
        if elem in _PRIMITIVE_BYTES:
            size = _PRIMITIVE_BYTES[elem]
            lines.append(f'if n: {_align(size)}; p += {size} * n' if size > 1 else 'p += n')
        else:
            lines.append(f'for e in {var}:')
            _element(elem, 'e', lines, '    ', env)
        return
    m = _ARR.match(t)
    if m:
        elem, count = m.group(1).strip(), int(m.group(2))
        if elem in _PRIMITIVE_BYTES:
            size = _PRIMITIVE_BYTES[elem]
            if size > 1:
                lines.append(_align(size))
            lines.append(f'p += {size * count}')
        else:
            lines.append(f'for e in {var}:')
            _element(elem, 'e', lines, '    ', env)
        return
    _element(t, var, lines, '', env)


def _sizer(cls, strict: bool = False) -> Callable | None:
    """fn(msg, p) -> p after the message, for class cls (None if a field type is not sized)."""
    if cls in _sizers:
        fn = _sizers[cls]
        if fn is None and strict:
            raise _Unsized(cls.__name__)
        return fn
    env: dict[str, Any] = {}
    lines: list[str] = []
    try:
        fields = cls.get_fields_and_field_types()
        if not fields:
            lines.append('p += 1')        # an empty struct carries one (dummy) byte
        for name, t in fields.items():
            _field(t, f'm.{name}', lines, env)
    except _Unsized:
        _sizers[cls] = None
        if strict:
            raise
        return None
    src = 'def size(m, p):\n' + ''.join(f'    {line}\n' for line in lines if line) + '    return p\n'
    exec(compile(src, f'<cdr size of {cls.__module__}.{cls.__name__}>', 'exec'), env)  # noqa: S102 - generated above
    _sizers[cls] = env['size']
    return env['size']


def cdr_size(msg: Any) -> int | None:
    """Exact serialized size in bytes (4-byte encapsulation header included), or None if not sized."""
    fn = _sizers.get(type(msg)) if type(msg) in _sizers else _sizer(type(msg))
    if fn is None:
        return None
    return ENCAPSULATION_BYTES + fn(msg, 0)
