"""Bag constants, the error type, and ROS 2 type names and definitions from the installed interface files."""
from __future__ import annotations

import importlib
import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..errors import UserError

ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
METADATA_FILE = 'metadata.yaml'
PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
LIBRARY = 'flap_msgs_py.bag'
# Writer defaults (keyword arguments of BagWriter; the recorder reads its own from config/recorder.yaml).
CHUNK_SIZE_BYTES = 1 << 20      # close a chunk at this uncompressed size (bytes)
CHUNK_PERIOD_S = 0.5            # ... or this long (wall-clock s) after its first message
DEFINITION_SEPARATOR = '=' * 80
_MCAP_MAGIC = b'\x89MCAP0\r\n'
# rmw's "infinite" duration, as rosbag2 writes it in offered_qos_profiles.
_INFINITE_NS = 0x7FFFFFFFFFFFFFFF
_PRIMITIVES = frozenset(('bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                         'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'))
PROFILE_METADATA_NAME = 'rosbag2'


class BagError(UserError, RuntimeError):
    """A bag cannot be written or read: names the file and what is wrong."""


def normalize_type(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'."""
    parts = type_name.strip().split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    if len(parts) == 3 and all(parts):
        return type_name.strip()
    raise BagError(f'message type {type_name!r}: expected "pkg/msg/Type" (e.g. std_msgs/msg/String)')


def type_name_of(msg_or_cls: Any) -> str:
    """'pkg/msg/Type' of an rclpy message instance or class."""
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    parts = cls.__module__.split('.')
    if len(parts) < 2 or not hasattr(cls, '_TYPE_SUPPORT') and not hasattr(cls, 'get_fields_and_field_types'):
        raise BagError(f'{cls.__module__}.{cls.__name__} is not a ROS 2 message class')
    return f'{parts[0]}/{parts[1]}/{cls.__name__}'


@lru_cache(maxsize=None)
def message_class(type_name: str):
    """The installed rclpy message class of 'pkg/msg/Type'."""
    pkg, sub, name = normalize_type(type_name).split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.{sub}'), name)
    except (ImportError, AttributeError) as exc:
        raise BagError(f'message type {type_name!r} is not installed ({exc}); '
                       f'fix: install its interface package (e.g. pip install ros-{ROS_DISTRO}-{pkg.replace("_", "-")})') from None


def _share_dirs() -> list[Path]:
    """Install prefixes' share/ folders: AMENT_PREFIX_PATH entries, then this interpreter's prefix."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes += [sys.prefix, sys.base_prefix]
    seen, out = set(), []
    for p in prefixes:
        share = Path(p) / 'share'
        if share not in seen and share.is_dir():
            seen.add(share)
            out.append(share)
    return out


@lru_cache(maxsize=None)
def _interface_file(type_name: str, suffix: str) -> Path:
    pkg, sub, name = normalize_type(type_name).split('/')
    for share in _share_dirs():
        path = share / pkg / sub / f'{name}{suffix}'
        if path.is_file():
            return path
    # Beside the Python package (some installs keep share/ next to site-packages' prefix).
    try:
        mod = importlib.import_module(pkg)
        for base in Path(mod.__file__).resolve().parents:
            path = base / 'share' / pkg / sub / f'{name}{suffix}'
            if path.is_file():
                return path
    except (ImportError, TypeError):
        pass
    raise BagError(f'interface file {pkg}/{sub}/{name}{suffix} not found under '
                   f'{", ".join(str(s) for s in _share_dirs()) or "(no share folder)"}; '
                   f'fix: install the interface package or add its prefix to AMENT_PREFIX_PATH')


def _nested_types(text: str, pkg: str) -> list[str]:
    """Nested message types ('pkg/msg/Type') named by the fields of a .msg text, in order."""
    out = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        ftype = line.split()[0]
        if '=' in ftype:
            continue
        base = re.sub(r'\[.*\]$', '', ftype)
        base = re.sub(r'<=\d+$', '', base)
        if base in _PRIMITIVES:
            continue
        if base == 'Header':
            full = 'std_msgs/msg/Header'
        elif '/' in base:
            full = normalize_type(base)
        else:
            full = f'{pkg}/msg/{base}'
        if full not in out:
            out.append(full)
    return out


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """Full concatenated ros2msg definition of a type, as rosbag2 writes it into MCAP schemas.

    The main .msg text, then for every nested type (depth first, each once) a line of 80 '=',
    'MSG: pkg/Type' and that type's .msg text.
    """
    root = normalize_type(type_name)

    def text_of(t: str) -> str:
        return _interface_file(t, '.msg').read_text(encoding='utf-8')

    parts, seen = [text_of(root).rstrip('\n') + '\n'], {root}
    stack = list(reversed(_nested_types(parts[0], root.split('/')[0])))
    while stack:
        t = stack.pop()
        if t in seen:
            continue
        seen.add(t)
        text = text_of(t).rstrip('\n') + '\n'
        pkg, _, name = t.split('/')
        parts.append(f'{DEFINITION_SEPARATOR}\nMSG: {pkg}/{name}\n{text}')
        stack.extend(reversed([n for n in _nested_types(text, pkg) if n not in seen]))
    return ''.join(parts)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """RIHS01 type description hash from the installed <Type>.json ('' if none is installed)."""
    t = normalize_type(type_name)
    try:
        data = json.loads(_interface_file(t, '.json').read_text(encoding='utf-8'))
    except (BagError, ValueError):
        return ''
    for entry in data.get('type_hashes', []):
        if entry.get('type_name') == t:
            return entry.get('hash_string', '')
    return ''
